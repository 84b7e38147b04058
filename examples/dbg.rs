use trafficscope::*;
fn main() {
    let mut src = video::open(std::path::Path::new("../shared/data/cdnet-highway/input")).unwrap();
    let mut frames = vec![];
    for _ in 0..300 { frames.push(src.next_frame().unwrap().unwrap()); }
    let p = Params::default();
    let mut m = pipeline::background::BackgroundModel::from_frames(&frames[..100], &p).unwrap();
    let (x, y) = (300usize, 30usize);
    let i = (y * 320 + x) * 3;
    println!("mean {:?} std {:?}", &m.mean[i..i+3], &m.std[i..i+3]);
    for k in 0..300 {
        let mask = m.apply(&frames[k], &p).unwrap();
        if k % 10 == 0 { println!("{k} px {:?} mean {:?} std {:?} fg {} cnt {}", &frames[k].data[i..i+3], &m.mean[i..i+3], &m.std[i..i+3], mask.data[y*320+x], m.counter[y*320+x]); }
    }
}
