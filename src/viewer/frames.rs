//! Decoded frames for a viewer: a worker thread that decodes requested frames (frame-exact,
//! through [`FrameSource::read_frame`]) and prefetches the ones that come next, into a cache
//! with a memory budget. The viewer looks frames up without waiting; a miss becomes a request.

use crate::image::ColorImage;
use crate::video::{FrameSource, SourceInfo};
use std::collections::HashMap;
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Frames kept by recency of use within a byte budget.
#[derive(Debug)]
pub struct FrameCache {
    budget_bytes: usize,
    used_bytes: usize,
    tick: u64,
    frames: HashMap<usize, (Arc<ColorImage>, u64)>,
}

impl FrameCache {
    pub fn new(budget_bytes: usize) -> Self {
        Self {
            budget_bytes,
            used_bytes: 0,
            tick: 0,
            frames: HashMap::new(),
        }
    }

    /// The frame, marking it used.
    pub fn get(&mut self, frame_idx: usize) -> Option<Arc<ColorImage>> {
        self.tick += 1;
        let tick = self.tick;
        self.frames.get_mut(&frame_idx).map(|(img, t)| {
            *t = tick;
            img.clone()
        })
    }

    pub fn contains(&self, frame_idx: usize) -> bool {
        self.frames.contains_key(&frame_idx)
    }

    /// Adds a frame, evicting the least recently used ones beyond the budget (the newest frame
    /// always stays, even when it alone is over the budget).
    pub fn insert(&mut self, frame_idx: usize, img: Arc<ColorImage>) {
        self.tick += 1;
        let bytes = img.data.len();
        if let Some((old, _)) = self.frames.insert(frame_idx, (img, self.tick)) {
            self.used_bytes -= old.data.len();
        }
        self.used_bytes += bytes;
        while self.used_bytes > self.budget_bytes && self.frames.len() > 1 {
            let Some((&oldest, _)) = self
                .frames
                .iter()
                .filter(|(&k, _)| k != frame_idx)
                .min_by_key(|(_, (_, t))| *t)
            else {
                break;
            };
            if let Some((img, _)) = self.frames.remove(&oldest) {
                self.used_bytes -= img.data.len();
            }
        }
    }

    /// Adds a frame only if it fits in the budget without evicting anything (used to fill the
    /// cache in the background, for example with the frames the analysis decodes anyway).
    /// Returns whether it was added.
    pub fn insert_if_room(&mut self, frame_idx: usize, img: Arc<ColorImage>) -> bool {
        if self.frames.contains_key(&frame_idx) {
            return true;
        }
        if self.used_bytes + img.data.len() > self.budget_bytes {
            return false;
        }
        self.tick += 1;
        self.used_bytes += img.data.len();
        // Background frames count as the least recently used.
        self.frames.insert(frame_idx, (img, 0));
        true
    }

    pub fn used_bytes(&self) -> usize {
        self.used_bytes
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    pub fn set_budget(&mut self, budget_bytes: usize) {
        self.budget_bytes = budget_bytes;
    }
}

struct Request {
    frame_idx: usize,
    /// Frames after it to prefetch (playing forward).
    ahead: usize,
}

/// Frames before the playhead the worker decodes into the cache once it is idle, so that
/// stepping back is served from memory and never waits on decoding a whole group of frames
/// from its keyframe; at most a quarter of the budget.
pub const BEHIND: usize = 48;

/// How many frames before the playhead are kept decoded with this budget and frame size.
fn behind_for(budget_bytes: usize, frame_bytes: usize) -> usize {
    (budget_bytes / 4 / frame_bytes.max(1)).min(BEHIND)
}

/// Once the requested frames are in: the [`BEHIND`] frames before `frame_idx` decoded into the
/// cache (one seek, then in order), giving way at once to a new request, which is returned.
/// Errors are left to a request for that frame to report.
fn fill_behind(
    source: &mut dyn FrameSource,
    cache: &Mutex<FrameCache>,
    rx: &Receiver<Request>,
    frame_idx: usize,
) -> Option<Request> {
    let frame_bytes = source.info().width * source.info().height * 3;
    let first_missing = {
        let c = cache.lock().ok()?;
        let from = frame_idx.saturating_sub(behind_for(c.budget_bytes, frame_bytes));
        (from..frame_idx).find(|&k| !c.contains(k))?
    };
    for k in first_missing..frame_idx {
        match rx.try_recv() {
            Ok(r) => return Some(r),
            // The server is gone: stop at once (no decoding past its life).
            Err(mpsc::TryRecvError::Disconnected) => return None,
            Err(mpsc::TryRecvError::Empty) => {}
        }
        if cache.lock().map(|c| c.contains(k)).unwrap_or(true) {
            continue;
        }
        match source.read_frame(k) {
            Ok(img) => {
                if let Ok(mut c) = cache.lock() {
                    c.insert(k, Arc::new(img));
                }
            }
            Err(_) => return None,
        }
    }
    None
}

/// Serves frames of one source from a worker thread named `frames`.
pub struct FrameServer {
    info: SourceInfo,
    cache: Arc<Mutex<FrameCache>>,
    tx: Sender<Request>,
    errors: Receiver<(usize, String)>,
    last_request: Option<usize>,
    /// The worker, joined when the server is dropped: it finishes the frame it is decoding
    /// and stops (a worker left decoding while the process exits can crash in the decoder's
    /// teardown).
    worker: Option<std::thread::JoinHandle<()>>,
}

impl Drop for FrameServer {
    fn drop(&mut self) {
        // Disconnect the worker's channel, then wait for it.
        let (closed, _) = mpsc::channel();
        drop(std::mem::replace(&mut self.tx, closed));
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

impl FrameServer {
    /// Starts serving `source`; `notify` is called whenever a requested frame becomes available.
    pub fn new(
        mut source: Box<dyn FrameSource>,
        budget_bytes: usize,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        let info = source.info().clone();
        let cache = Arc::new(Mutex::new(FrameCache::new(budget_bytes)));
        let (tx, rx) = mpsc::channel::<Request>();
        let (etx, errors) = mpsc::channel();
        let c = cache.clone();
        let frame_count = info.frame_count;
        let worker = move || {
            let mut pending: Option<Request> = None;
            loop {
                let req = match pending.take() {
                    Some(r) => r,
                    None => match rx.recv() {
                        Ok(r) => r,
                        Err(_) => return,
                    },
                };
                // Only the latest request matters.
                let mut req = req;
                while let Ok(r) = rx.try_recv() {
                    req = r;
                }
                let end = (req.frame_idx + 1 + req.ahead).min(frame_count.max(req.frame_idx + 1));
                let mut failed = false;
                for k in req.frame_idx..end {
                    if k > req.frame_idx {
                        // Prefetching: give way to a newer request at once; stop when the
                        // server is gone.
                        match rx.try_recv() {
                            Ok(r) => {
                                pending = Some(r);
                                break;
                            }
                            Err(mpsc::TryRecvError::Disconnected) => return,
                            Err(mpsc::TryRecvError::Empty) => {}
                        }
                    }
                    let cached = c.lock().map(|c| c.contains(k)).unwrap_or(false);
                    if cached {
                        continue;
                    }
                    match source.read_frame(k) {
                        Ok(img) => {
                            if let Ok(mut c) = c.lock() {
                                c.insert(k, Arc::new(img));
                            }
                            if k == req.frame_idx {
                                notify();
                            }
                        }
                        Err(e) => {
                            let _ = etx.send((k, e.to_string()));
                            notify();
                            failed = true;
                            break;
                        }
                    }
                }
                if pending.is_none() && !failed {
                    pending = fill_behind(&mut *source, &c, &rx, req.frame_idx);
                }
            }
        };
        // If the thread cannot start, requests go nowhere and `errors` reports nothing; the
        // viewer then shows "loading": acceptable for a failure this rare.
        let worker = std::thread::Builder::new()
            .name("frames".into())
            .spawn(worker)
            .ok();
        Self {
            info,
            cache,
            tx,
            errors,
            last_request: None,
            worker,
        }
    }

    pub fn info(&self) -> &SourceInfo {
        &self.info
    }

    /// The frame if it is decoded; otherwise `None`, and it is requested (with `ahead` frames
    /// after it to prefetch).
    pub fn get(&mut self, frame_idx: usize, ahead: usize) -> Option<Arc<ColorImage>> {
        // One look at the cache: the frame, and whether the next ones (half of `ahead`) are in.
        let last = (frame_idx + ahead / 2).min(self.info.frame_count.saturating_sub(1));
        let frame_bytes = self.info.width * self.info.height * 3;
        let (hit, need_prefetch) = match self.cache.lock() {
            Ok(mut c) => {
                let hit = c.get(frame_idx);
                let missing = ahead > 0 && !(frame_idx + 1..=last).all(|k| c.contains(k));
                // Half the frames kept behind stepped through: the worker decodes more.
                let back = frame_idx.saturating_sub(behind_for(c.budget_bytes, frame_bytes) / 2);
                let behind = back < frame_idx && !c.contains(back);
                (hit, missing || behind)
            }
            Err(_) => (None, false),
        };
        if (hit.is_none() || need_prefetch) && self.last_request != Some(frame_idx) {
            let _ = self.tx.send(Request { frame_idx, ahead });
            self.last_request = Some(frame_idx);
        }
        hit
    }

    /// Waits (up to `timeout`) for a frame: for tests, benchmarks and exports, not the UI.
    pub fn get_blocking(&mut self, frame_idx: usize, timeout: Duration) -> Option<Arc<ColorImage>> {
        let start = Instant::now();
        self.last_request = None;
        loop {
            if let Some(f) = self.get(frame_idx, 0) {
                return Some(f);
            }
            if start.elapsed() > timeout || self.take_errors().iter().any(|(k, _)| *k == frame_idx)
            {
                return None;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
    }

    /// Decoding errors since the last call: (frame index, message).
    pub fn take_errors(&self) -> Vec<(usize, String)> {
        self.errors.try_iter().collect()
    }

    /// The shared cache, for filling it from elsewhere (see [`FrameCache::insert_if_room`]).
    pub fn cache(&self) -> Arc<Mutex<FrameCache>> {
        self.cache.clone()
    }

    /// Bytes of decoded frames held.
    pub fn cache_bytes(&self) -> usize {
        self.cache.lock().map(|c| c.used_bytes()).unwrap_or(0)
    }

    /// Changes the memory budget.
    pub fn set_budget(&self, budget_bytes: usize) {
        if let Ok(mut c) = self.cache.lock() {
            c.set_budget(budget_bytes);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_keeps_within_budget_by_recency() {
        let img = || Arc::new(ColorImage::new(10, 10)); // 300 bytes
        let mut c = FrameCache::new(1000);
        for k in 0..3 {
            c.insert(k, img());
        }
        assert_eq!(c.len(), 3);
        assert!(c.get(0).is_some()); // 0 is now the most recent
        c.insert(3, img());
        assert_eq!(c.len(), 3);
        assert!(c.contains(0) && !c.contains(1) && c.contains(2) && c.contains(3));
        assert!(c.used_bytes() <= 1000);
        let mut tiny = FrameCache::new(10);
        tiny.insert(5, img());
        assert!(
            tiny.contains(5),
            "the newest frame stays even alone over budget"
        );
    }

    #[test]
    fn the_frames_before_the_playhead_are_decoded_once_the_server_is_idle() {
        let spec = crate::video::synth::three_objects_scene(None);
        let mut server = FrameServer::new(Box::new(spec.source()), 400 * 320 * 240 * 3, || {});
        let k = 150;
        assert!(server.get_blocking(k, Duration::from_secs(20)).is_some());
        // Without another request the worker fills the frames behind.
        let start = Instant::now();
        let all_in = |s: &FrameServer| {
            let c = s.cache.lock().unwrap();
            (k - BEHIND..k).all(|j| c.contains(j))
        };
        while !all_in(&server) {
            assert!(start.elapsed() < Duration::from_secs(20), "not filled");
            std::thread::sleep(Duration::from_millis(5));
        }
        // Stepping back: every frame there at once, and exact.
        for j in (k - BEHIND..k).rev() {
            let f = server.get(j, 0).expect("served from the cache");
            assert!(*f == spec.frame(j), "frame {j}");
        }
    }

    /// Step-back latency on a real clip (PETS vtest.avi), as in the app: a frame shown after a
    /// seek, a second to look at it, then Left pressed five times (100 ms apart); with a budget
    /// too small to keep frames behind the playhead (as before they were kept) and with the
    /// default one. A measurement: `cargo test --lib step_back_latency -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn step_back_latency() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/data/pets2009-s2l1/vtest.avi");
        if !path.exists() {
            eprintln!("skipped: {} is not here", path.display());
            return;
        }
        for (name, budget) in [
            ("none kept behind", 3 * 768 * 576 * 3),
            ("default", 512 << 20),
        ] {
            let source = crate::video::open(&path).expect("vtest opens");
            let mut server = FrameServer::new(source, budget, || {});
            let mut times = Vec::new();
            for k in [110usize, 250, 400, 600] {
                server
                    .get_blocking(k, Duration::from_secs(60))
                    .expect("frame");
                std::thread::sleep(Duration::from_millis(1000));
                for j in 1..=5 {
                    let t = Instant::now();
                    server
                        .get_blocking(k - j, Duration::from_secs(60))
                        .expect("frame");
                    times.push(t.elapsed().as_secs_f64() * 1000.0);
                    std::thread::sleep(Duration::from_millis(100));
                }
            }
            times.sort_by(|a, b| a.total_cmp(b));
            println!(
                "{{\"behind\": {name:?}, \"steps\": {}, \"median_ms\": {:.1}, \"max_ms\": {:.1}}}",
                times.len(),
                times[times.len() / 2],
                times[times.len() - 1]
            );
        }
    }

    #[test]
    fn server_gives_the_exact_frames_of_the_source() {
        let spec = crate::video::synth::three_objects_scene(None);
        let mut server = FrameServer::new(Box::new(spec.source()), 50 * 320 * 240 * 3, || {});
        for k in [5usize, 150, 3, 219, 100] {
            let f = server
                .get_blocking(k, Duration::from_secs(20))
                .expect("frame arrives");
            assert!(*f == spec.frame(k), "frame {k}");
        }
        assert!(server.get_blocking(500, Duration::from_secs(5)).is_none());
        assert!(server.cache_bytes() <= 50 * 320 * 240 * 3);
    }
}
