//! The review queue's commands: a batch's output folder read ([`review::read`]), its clips
//! opened one by one, each with the parameters it was run with, its results (the batch's
//! `tracks.txt`, as results under review), its ground truth and its lines.

use super::{LineCmd, QueueCmd};
use crate::app::dialogs::Purpose;
use crate::app::{lines, TrafficscopeApp};
use std::path::Path;
use trafficscope::experiment::batch::marker;
use trafficscope::experiment::batch::review::{self, ReviewClip};
use trafficscope::experiment::batch::summary::Status;
use trafficscope::labelling::project::absolute;

impl TrafficscopeApp {
    pub(crate) fn queue_command(&mut self, c: QueueCmd) {
        match c {
            QueueCmd::OpenBatch(p) => self.open_batch(&p),
            QueueCmd::OpenBatchDialog => self.choose(Purpose::OpenBatch),
            QueueCmd::Step(forward) => self.step_queue(forward),
            QueueCmd::Go(i) => self.open_queue_clip(i),
            QueueCmd::SkipFailed(on) => self.queue.skip_failed = on,
            QueueCmd::TogglePanel => {
                if self.queue.review.is_some() {
                    self.queue.open = !self.queue.open;
                }
            }
            QueueCmd::Close => {
                self.queue.review = None;
                self.queue.current = None;
            }
        }
    }

    /// Reads the batch `path` names and opens its first clip (the clip folder named, else the
    /// first that did not fail); a folder that is no batch's is a message.
    pub(crate) fn open_batch(&mut self, path: &Path) {
        match review::read(path) {
            Ok((r, at)) => {
                self.queue.review = Some(r);
                self.queue.current = None;
                self.queue.open = true;
                if let Some(i) = at.or_else(|| self.queue.first()) {
                    self.open_queue_clip(i);
                }
            }
            Err(e) => self
                .notices
                .error("queue", format!("Cannot open the batch: {e}")),
        }
    }

    fn step_queue(&mut self, forward: bool) {
        if self.queue.review.is_none() {
            self.notices
                .info("queue", "No batch open: File > Open batch results…");
            return;
        }
        match self.queue.step(forward) {
            Some(i) => self.open_queue_clip(i),
            None => {
                let skipped = if self.queue.skip_failed {
                    " (failed clips are skipped)"
                } else {
                    ""
                };
                let which = if forward { "after" } else { "before" };
                self.notices.info(
                    "queue",
                    format!("No clip {which} this one in the batch{skipped}."),
                );
            }
        }
    }

    /// Opens the queue's clip `i`: the clip with the parameters it was run with, then its
    /// ground truth, lines and results. A clip whose source is missing, or does not open, is a
    /// message, and no clip is shown (the queue highlights it).
    pub(crate) fn open_queue_clip(&mut self, i: usize) {
        let Some(c) = self.queue.clip(i).cloned() else {
            return;
        };
        self.queue.current = Some(i);
        // What was said about the batch's last clip is about it.
        self.notices.dismiss_what("queue");
        let failed = (c.status == Status::Failed)
            .then(|| format!("{} failed in the batch: {}", c.name, c.error));
        if c.source_missing() {
            self.close_clip();
            self.notices.error("queue", format!(
                "The source of {} is missing: {} is not there (moved or deleted?). Its results are in {}.",
                c.name,
                c.source.display(),
                c.folder.display()
            ));
            return;
        }
        let done_json = c.folder.join(marker::DONE_FILE);
        self.open_with = c
            .params
            .clone()
            .map(|p| (p, format!("the batch's, from {}", done_json.display())));
        // What goes wrong from here is said as one message about the clip.
        let mark = self.notices.mark();
        // No lines of the clip before: the clip's own (its project's), then the batch's.
        self.lines.lines.clear();
        self.lines.message = None;
        self.lines.changed();
        self.open(&c.source);
        self.open_with = None;
        let opened = self
            .clip
            .as_ref()
            .is_some_and(|k| k.path == absolute(&c.source));
        if !opened {
            let e = self.notices.take_since(mark).join(" ");
            self.close_clip();
            // A clip that failed in the batch says why once (its opening fails alike).
            self.notices.error(
                "queue",
                match c.status {
                    Status::Failed => format!(
                        "{} failed in the batch, and does not open here: {}",
                        c.name, c.error
                    ),
                    _ => format!("{}: {e}", c.name),
                },
            );
            return;
        }
        let mut problems = self.notices.take_since(mark);
        self.load_batch_files(&c, &mut problems);
        // What loading its files said.
        problems.extend(self.notices.take_since(mark));
        problems.extend(failed);
        if !problems.is_empty() {
            self.notices.error("queue", problems.join(" "));
        }
    }

    /// The clip's ground truth, lines and results from the batch, onto the clip just opened.
    fn load_batch_files(&mut self, c: &ReviewClip, problems: &mut Vec<String>) {
        if let Some(g) = &c.gt {
            if g.exists() {
                self.load_ground_truth(g);
            } else {
                problems.push(format!(
                    "The ground truth {} was run with, {}, is not there.",
                    c.name,
                    g.display()
                ));
            }
        }
        if let Some(l) = &c.lines {
            let load = LineCmd::Load(l.clone());
            lines::apply(&mut self.lines, self.clip.as_ref(), &mut self.notices, load);
        }
        match &c.tracks {
            Some(t) => self.open_results(t),
            None => problems.push(format!(
                "{} has no results in the batch ({} has no tracks.txt).",
                c.name,
                c.folder.display()
            )),
        }
        // The evaluation window the batch scored (its ground truth's frames it processed), so
        // that the evaluation window gives the summary's scores.
        if let Some(s) = c.result.as_ref().and_then(|r| r.scores) {
            self.eval.asked = Some((s.first, s.last));
        }
    }

    /// No clip open (its unsaved labels saved first, or kept in a recovery file).
    fn close_clip(&mut self) {
        let rescued = self.rescue_labels();
        self.clip = None;
        self.labelling.selected = None;
        self.labelling.gesture = None;
        self.eval.asked = None;
        if let Some(m) = rescued {
            self.notices.error("queue", m);
        }
    }
}
