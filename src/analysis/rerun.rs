//! The one re-run policy: after a parameter change, which stored results stay valid and which
//! stage the clip is re-analysed from. The app's tuning and `sweep` both go through it.

use super::{AnalysisEvent, AnalysisHandle, AnalysisStore, Request};
use crate::params::Stage;
use crate::{Error, Params, Result};

/// Where a re-run starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rerun {
    /// Only the classes and counts change (recognition parameters, the run finished).
    Reclassify,
    /// Tracking again on the stored detections.
    Tracking,
    /// Morphology, components and tracking again on the stored raw masks.
    Detection,
    /// The whole clip again, background model included.
    Background,
}

/// What a change from `old` to `new` re-runs, given what `store` holds (`frame_count`: the
/// clip's frames). `None` when nothing changes. A run still in progress re-runs from where it
/// started at the latest; stored results are used only where every frame has them.
pub fn plan(
    store: &AnalysisStore,
    frame_count: usize,
    old: &Params,
    new: &Params,
) -> Option<Rerun> {
    let mut stage = store.settle(old).rerun_from(&store.settle(new))?;
    let running = !store.finished;
    if running {
        stage = stage.min(store.from.unwrap_or(Stage::Background));
    }
    // Every frame has a record whose earlier stages are valid (a run in progress from a later
    // stage than the change leaves them so).
    let complete = store.finished || (running && store.records.len() >= frame_count);
    let all_raw = store.records.iter().all(|r| r.raw.is_some());
    Some(match stage {
        Stage::Recognition if !running => Rerun::Reclassify,
        Stage::Recognition | Stage::Tracking if complete => Rerun::Tracking,
        Stage::Recognition | Stage::Tracking | Stage::Detection if complete && all_raw => {
            Rerun::Detection
        }
        _ => Rerun::Background,
    })
}

/// Starts `rerun` with `new` on `store` (which is told at once that a new run is under way),
/// detection within `roi`. `full` starts a whole analysis of the clip (the caller knows its
/// source; it must use `roi` too). `None` when the change was applied in place (a
/// reclassification).
pub fn start(
    rerun: Rerun,
    store: &mut AnalysisStore,
    new: &Params,
    roi: Option<std::sync::Arc<crate::pipeline::Roi>>,
    full: impl FnOnce(Params) -> AnalysisHandle,
    notify: impl Fn() + Send + 'static,
) -> Option<AnalysisHandle> {
    let info = store.info.clone();
    // Later stages re-run with the run's own decisions (its stabilisation, its scene).
    let settled = store.settle(new);
    match (rerun, info) {
        (Rerun::Reclassify, _) => {
            store.reclassify(&settled);
            None
        }
        (Rerun::Tracking, Some(info)) => {
            let detections = store.detections();
            store.begin(Stage::Tracking);
            let request = Request::detections(info, detections);
            Some(AnalysisHandle::start(request, settled, notify))
        }
        (Rerun::Detection, Some(info)) => {
            let raw = store.raw_masks().unwrap_or_default();
            store.begin(Stage::Detection);
            let request = Request::masks(info, raw).within(roi);
            Some(AnalysisHandle::start(request, settled, notify))
        }
        _ => {
            store.begin(Stage::Background);
            Some(full(new.clone()))
        }
    }
}

impl AnalysisHandle {
    /// Waits for the run to end, applying its events to `store`.
    pub fn wait_into(self, store: &mut AnalysisStore) -> Result<()> {
        self.wait_into_unless(store, &std::sync::atomic::AtomicBool::new(false))
            .map(|_| ())
    }

    /// [`AnalysisHandle::wait_into`], cancelling the run as soon as `stop` is set: `false`
    /// when it was stopped before the end (the store then holds a part of the clip).
    pub fn wait_into_unless(
        self,
        store: &mut AnalysisStore,
        stop: &std::sync::atomic::AtomicBool,
    ) -> Result<bool> {
        // Every event that has come, then `stop`, then a millisecond's wait for more; a
        // worker gone without its last event is an error (`next_event`), not a wait forever.
        loop {
            match self.next_event(std::time::Duration::from_millis(1))? {
                // The error itself (this is its only holder once the worker has sent it).
                Some(AnalysisEvent::Failed(e)) => {
                    return Err(std::sync::Arc::try_unwrap(e)
                        .unwrap_or_else(|shared| Error::Invalid(shared.to_string())))
                }
                Some(e) => {
                    let end = matches!(e, AnalysisEvent::Finished { .. });
                    store.apply(e);
                    if end {
                        return Ok(true);
                    }
                }
                None if stop.load(std::sync::atomic::Ordering::Relaxed) => {
                    self.cancel();
                    return Ok(false);
                }
                None => {}
            }
        }
    }
}
