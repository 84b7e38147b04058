//! Counting lines on a synthetic clip with known motion: exact crossings per class and direction.

use trafficscope::analysis::counting::{count_objects, CountingLine, Direction, LineCounter};
use trafficscope::class::Class;
use trafficscope::video::synth::three_objects_scene;
use trafficscope::Params;

#[test]
fn crossings_of_the_standard_scene_per_class_and_direction() {
    // The car goes right along y ≈ 52, the bike left along y ≈ 134..150, the pedestrian down
    // along x = 206 (see `three_objects_scene`).
    let spec = three_objects_scene(None);
    let lines = vec![
        // Vertical, drawn top to bottom: leftwards is positive.
        CountingLine::new("v", (160.0, 0.0), (160.0, 240.0)),
        // Horizontal, drawn left to right, from x = 195: downwards is positive. The bike passes
        // y = 150 near x = 187, beyond its left end.
        CountingLine::new("h", (195.0, 150.0), (320.0, 150.0)),
        // Crossed by nothing (the bike passes x = 300 near y = 135, above it).
        CountingLine::new("none", (300.0, 180.0), (300.0, 240.0)),
    ];
    let mut live = LineCounter::new(lines.clone());
    let mut live_counts = Vec::new();
    let summary =
        trafficscope::analysis::run::run(Box::new(spec.source()), &Params::paper(), None, |r| {
            live.step(r.frame_idx, &r.objects);
            live_counts.push(live.counts());
            Ok(())
        })
        .unwrap();
    let whole = count_objects(&lines, &summary.objects);
    assert_eq!(
        whole.events(),
        live.events(),
        "frame by frame = whole result"
    );

    let c = whole.counts();
    let one = |class: Class| {
        let mut k = trafficscope::pipeline::Counts::default();
        match class {
            Class::Car => k.car = 1,
            Class::Bike => k.bike = 1,
            Class::Pedestrian => k.pedestrian = 1,
        }
        k
    };
    let zero = trafficscope::pipeline::Counts::default();
    assert_eq!(
        (c[0].positive, c[0].negative),
        (one(Class::Bike), one(Class::Car))
    );
    assert_eq!(
        (c[1].positive, c[1].negative),
        (one(Class::Pedestrian), zero)
    );
    assert_eq!((c[2].positive, c[2].negative), (zero, zero));

    // The frames, from the true motion: the car's centre 34 + 4k passes 160 between frames 31
    // and 32; the bike's 310 − 1.5(k − 30) is on the line at 130 and past it at 131; the
    // pedestrian's 28 + 3(k − 100) passes 150 between 140 and 141.
    let frame = |class: Class, line: usize| {
        whole
            .events()
            .iter()
            .find(|e| e.class == class && e.line == line)
            .map(|e| (e.frame_idx, e.direction))
            .unwrap()
    };
    assert_eq!(frame(Class::Car, 0), (32, Direction::Negative));
    assert_eq!(frame(Class::Bike, 0), (131, Direction::Positive));
    assert_eq!(frame(Class::Pedestrian, 1), (141, Direction::Positive));

    // Live counts up to a frame.
    assert_eq!(live_counts[31][0].total().total(), 0);
    assert_eq!(live_counts[32][0].total().total(), 1);
    assert_eq!(whole.counts_through(130)[0].total().total(), 1);
    assert_eq!(whole.counts_through(131)[0].total().total(), 2);
    assert_eq!(live_counts.last().unwrap(), &c);
}
