use trafficscope::*;
fn main() {
    let spec = synth::three_objects_scene(Some((150, 6, -4)));
    let mut v = vec![];
    run::run(Box::new(spec.source()), &Params::default(), None, |r| {
        v.push(r.clone());
        Ok(())
    })
    .unwrap();
    for r in &v {
        let t = spec.truth(r.frame_idx);
        for (i, b) in &t {
            let hit = r
                .objects
                .iter()
                .filter(|o| o.detected)
                .map(|o| (o.id, o.bbox.iou(b), o.bbox))
                .max_by(|a, b| a.1.partial_cmp(&b.1).unwrap());
            if hit.map(|h| h.1 < 0.6).unwrap_or(true) {
                println!(
                    "frame {} obj {} truth {:?} best {:?} ndet {}",
                    r.frame_idx,
                    i,
                    b,
                    hit,
                    r.detections.len()
                );
            }
        }
    }
}
