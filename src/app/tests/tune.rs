//! The "Tune…" section of the parameters panel: a search on a worker, its best score plotted as
//! it goes, the result taken as B against the parameters it started from (A).

use super::support::*;
use crate::app::*;
use egui::Key;
use egui_kittest::kittest::Queryable;

#[test]
fn tuning_runs_on_a_worker_and_its_result_lands_as_b() {
    let mut h = bundled_harness((1100.0, 900.0));
    analysed(&mut h);
    assert!(
        clip(&h).ground_truth.is_some(),
        "highway.json loads with the clip"
    );
    let start = clip(&h).params.clone();
    h.key_press(Key::P);
    h.run_steps(2);
    h.get_by_label("Tune…").click();
    h.run_steps(2);
    h.state_mut().command(Command::TuneSettings {
        score: trafficscope::experiment::tune::Score::Mota,
        keys: "confirm_hits,max_missed,c".into(),
        budget: 500,
    });
    h.step();
    h.get_by_label("Run tuning").click();
    h.step();
    assert!(h.state().tune.running);
    // Stopped once the best score so far has risen above the start's: the result is the best
    // set so far.
    step_until(&mut h, "a better set", |a| {
        let l = a.tune.live.lock().unwrap();
        l.best.len() > 1 && l.best.last().unwrap()[1] > l.best[0][1]
    });
    h.get_by_label("Stop tuning").click();
    h.step();
    step_until(&mut h, "the search to stop", |a| !a.tune.running);
    h.run_steps(2);
    let r = h
        .state()
        .tune
        .result
        .lock()
        .unwrap()
        .clone()
        .unwrap()
        .unwrap();
    assert_eq!(r.stop, trafficscope::experiment::tune::Stop::Interrupted);
    assert_eq!(r.start.params, start);
    assert!(r.trail.len() < 500, "{}", r.trail.len());
    assert!(
        r.best.score > r.start.score,
        "{} → {}",
        r.start.score,
        r.best.score
    );
    assert_eq!(
        h.state().tune.live.lock().unwrap().best.len(),
        r.trail.len()
    );
    h.get_by_label_contains("sets in");
    h.get_by_label("Use as B").click();
    h.run_steps(2);
    let c = clip(&h);
    assert_eq!(c.params, r.best.params, "B is the tuned set");
    assert_eq!(
        c.pinned.as_ref().map(|p| p.params.clone()),
        Some(start.clone()),
        "A is the set the search started from"
    );
    // Other parameters tried, then Use as B again: the pinned A stays (it is not replaced by
    // whatever is in use without a word).
    let mut other = r.best.params.clone();
    other.set("c", 3.0).unwrap();
    h.state_mut().command(Command::SetParams(other));
    h.run_steps(2);
    h.get_by_label("Use as B").click();
    h.run_steps(2);
    let c = clip(&h);
    assert_eq!(c.params, r.best.params);
    assert_eq!(c.pinned.as_ref().map(|p| p.params.clone()), Some(start));
}
