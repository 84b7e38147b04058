use trafficscope::eval::pixel::PixelCounts;
use trafficscope::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let src_path = args
        .get(1)
        .cloned()
        .unwrap_or("../shared/data/cdnet-highway/input".into());
    let mut params = Params::default();
    for kv in &args[2..] {
        let (k, v) = kv.split_once('=').unwrap();
        if k == "merge_split" {
            params.merge_split = v == "1"
        } else {
            params.set(k, v.parse().unwrap()).unwrap();
        }
    }
    let src = video::open(std::path::Path::new(&src_path)).unwrap();
    let mut c = PixelCounts::default();
    let gtdir = std::path::Path::new("../shared/data/cdnet-highway/groundtruth");
    let s = run::run(src, &params, None, |r| {
        let k = r.frame_idx + 1;
        if (470..=700).contains(&k) {
            let gt = opencv::imgcodecs::imread(
                gtdir.join(format!("gt{k:06}.png")).to_str().unwrap(),
                opencv::imgcodecs::IMREAD_GRAYSCALE,
            )
            .unwrap();
            use opencv::prelude::*;
            c.add_frame(&r.mask.data, gt.data_bytes().unwrap(), None);
        }
        Ok(())
    })
    .unwrap();
    let sc = c.scores();
    println!(
        "F {:.4} P {:.3} R {:.3} counts {:?} fps {:.0}",
        sc.f_measure,
        sc.precision,
        sc.recall,
        s.counts,
        s.fps()
    );
}
