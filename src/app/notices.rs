//! The app's one queue of messages for the user: errors, warnings and notices of
//! what was done, shown as banners stacked under the menu bar. A second message no longer
//! replaces the first: each stays until dismissed (errors, warnings) or for
//! [`INFO_SECS`] (notices of what was done). A message already shown is not shown twice.

/// How long a notice of what was done stays, in seconds.
pub const INFO_SECS: f64 = 8.0;
/// How many messages are kept (the oldest notices go first, then the oldest errors).
pub const CAP: usize = 20;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Error,
    Warning,
    Info,
}

/// One message.
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    /// Names it for [`Command::DismissNotice`](super::command::Command::DismissNotice).
    pub id: u64,
    pub level: Level,
    pub text: String,
    /// What it is about (`"analysis"`, `"queue"`, …): what made it can take its own back.
    pub what: &'static str,
    /// When it was first shown (the app's time, in seconds), `None` until then.
    pub at: Option<f64>,
    /// How many times it was pushed again while shown.
    pub repeats: u32,
}

impl Notice {
    /// The banner's text: errors say that they are.
    pub fn banner_text(&self) -> String {
        match self.level {
            Level::Error => format!("Error: {}", self.text),
            Level::Warning => format!("Warning: {}", self.text),
            Level::Info => self.text.clone(),
        }
    }

    /// The text as pushed ("Warning: " kept for a warning).
    pub fn pushed_text(&self) -> String {
        match self.level {
            Level::Warning => format!("Warning: {}", self.text),
            _ => self.text.clone(),
        }
    }
}

/// The queue, oldest first.
#[derive(Debug, Clone, Default)]
pub struct Notices {
    items: Vec<Notice>,
    next_id: u64,
    /// The banners beyond the newest are listed ("+N more" opened).
    pub expanded: bool,
}

impl Notices {
    /// Adds a message; the same (level and text) already shown is moved to the end and shown
    /// afresh instead. Returns its id.
    pub fn push(&mut self, level: Level, what: &'static str, text: impl Into<String>) -> u64 {
        let text = text.into();
        if let Some(k) = self
            .items
            .iter()
            .position(|n| n.level == level && n.text == text)
        {
            let mut n = self.items.remove(k);
            n.repeats += 1;
            n.at = None;
            n.what = what;
            let id = n.id;
            self.items.push(n);
            return id;
        }
        let id = self.next_id;
        self.next_id += 1;
        self.items.push(Notice {
            id,
            level,
            text,
            what,
            at: None,
            repeats: 0,
        });
        while self.items.len() > CAP {
            let k = self
                .items
                .iter()
                .position(|n| n.level == Level::Info)
                .unwrap_or(0);
            self.items.remove(k);
        }
        id
    }

    /// An error; a message that already says it is a warning (`"Warning: …"`) is one.
    pub fn error(&mut self, what: &'static str, text: impl Into<String>) {
        let text = text.into();
        match text.strip_prefix("Warning:") {
            Some(w) => self.push(Level::Warning, what, w.trim_start()),
            None => self.push(Level::Error, what, text),
        };
    }

    /// A notice of what was done (it goes after [`INFO_SECS`]).
    pub fn info(&mut self, what: &'static str, text: impl Into<String>) {
        self.push(Level::Info, what, text);
    }

    /// What came of an action: a notice of `done` when it worked, else the error after
    /// `failed` ("Cannot save …: the reason").
    pub fn report<E: std::fmt::Display>(
        &mut self,
        what: &'static str,
        result: Result<(), E>,
        done: impl FnOnce() -> String,
        failed: &str,
    ) {
        match result {
            Ok(()) => self.info(what, done()),
            Err(e) => self.error(what, format!("{failed}: {e}")),
        }
    }

    pub fn dismiss(&mut self, id: u64) {
        self.items.retain(|n| n.id != id);
    }

    pub fn dismiss_all(&mut self) {
        self.items.clear();
        self.expanded = false;
    }

    /// Takes back the messages about `what`.
    pub fn dismiss_what(&mut self, what: &str) {
        self.items.retain(|n| n.what != what);
    }

    /// Stamps the messages shown for the first time with `now` and lets notices older than
    /// [`INFO_SECS`] go. Returns whether a notice is still waiting to go.
    pub fn tick(&mut self, now: f64) -> bool {
        for n in &mut self.items {
            n.at.get_or_insert(now);
        }
        let fresh =
            |n: &Notice| n.level != Level::Info || n.at.is_some_and(|t| now - t < INFO_SECS);
        self.items.retain(fresh);
        if self.items.len() <= 1 {
            self.expanded = false;
        }
        self.items.iter().any(|n| n.level == Level::Info)
    }

    /// What is to be shown, first first: errors, then warnings, then notices, newest first
    /// within each.
    pub fn shown(&self) -> Vec<&Notice> {
        let mut v: Vec<&Notice> = self.items.iter().rev().collect();
        v.sort_by_key(|n| n.level);
        v
    }

    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// The newest message of `level`.
    #[cfg(test)]
    pub fn latest(&self, level: Level) -> Option<&Notice> {
        self.items.iter().rev().find(|n| n.level == level)
    }

    /// Where the queue is now: [`Self::take_since`] takes what is pushed after.
    pub fn mark(&self) -> u64 {
        self.next_id
    }

    /// Takes the errors and warnings first pushed after `mark` (their texts, oldest first), to
    /// say them as one (one shown before it and pushed again stays).
    pub fn take_since(&mut self, mark: u64) -> Vec<String> {
        let (taken, kept) = std::mem::take(&mut self.items)
            .into_iter()
            .partition(|n| n.id >= mark && n.level != Level::Info);
        self.items = kept;
        let taken: Vec<Notice> = taken;
        taken.into_iter().map(|n| n.pushed_text()).collect()
    }

    /// The errors and warnings, newest first, as they were pushed, in one text (`None`: none).
    #[cfg(test)]
    pub fn errors_text(&self) -> Option<String> {
        let v: Vec<String> = self
            .items
            .iter()
            .rev()
            .filter(|n| n.level != Level::Info)
            .map(Notice::pushed_text)
            .collect();
        (!v.is_empty()).then(|| v.join(" | "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_error_does_not_replace_the_first() {
        let mut q = Notices::default();
        let a = q.push(Level::Error, "open", "no such file");
        let b = q.push(Level::Error, "parameters", "Parameters refused: bad");
        q.tick(0.0);
        let texts: Vec<_> = q.shown().iter().map(|n| n.text.clone()).collect();
        assert_eq!(texts, ["Parameters refused: bad", "no such file"]);
        q.dismiss(b);
        assert_eq!(q.shown()[0].id, a);
        q.dismiss(a);
        assert!(q.is_empty());
    }

    #[test]
    fn the_same_message_is_shown_once() {
        let mut q = Notices::default();
        let a = q.push(Level::Error, "x", "boom");
        q.info("y", "saved");
        assert_eq!(q.push(Level::Error, "x", "boom"), a);
        assert_eq!(q.len(), 2);
        assert_eq!(q.latest(Level::Error).unwrap().repeats, 1);
        // An info with the same text as an error is another message.
        q.info("y", "boom");
        assert_eq!(q.len(), 3);
    }

    #[test]
    fn errors_come_first_then_warnings_then_notices() {
        let mut q = Notices::default();
        q.info("a", "done");
        q.error("a", "Warning: odd");
        q.error("a", "bad");
        let levels: Vec<_> = q.shown().iter().map(|n| n.level).collect();
        assert_eq!(levels, [Level::Error, Level::Warning, Level::Info]);
        assert_eq!(q.shown()[1].banner_text(), "Warning: odd");
        assert_eq!(q.shown()[0].banner_text(), "Error: bad");
    }

    #[test]
    fn notices_expire_and_errors_stay() {
        let mut q = Notices::default();
        q.error("a", "bad");
        q.info("a", "done");
        assert!(q.tick(10.0));
        assert!(q.tick(10.0 + INFO_SECS - 0.5));
        assert_eq!(q.len(), 2);
        assert!(!q.tick(10.0 + INFO_SECS));
        assert_eq!(q.len(), 1);
        assert!(!q.tick(1000.0));
        assert_eq!(q.shown()[0].text, "bad");
    }

    #[test]
    fn a_notice_pushed_again_is_shown_afresh() {
        let mut q = Notices::default();
        q.info("a", "done");
        q.tick(0.0);
        q.info("a", "done");
        q.tick(INFO_SECS - 1.0);
        assert!(q.tick(INFO_SECS + 1.0));
        assert_eq!(q.len(), 1);
    }

    #[test]
    fn the_queue_keeps_at_most_cap_and_drops_notices_first() {
        let mut q = Notices::default();
        q.info("a", "kept a while");
        for k in 0..CAP {
            q.error("a", format!("error {k}"));
        }
        assert_eq!(q.len(), CAP);
        assert!(q.latest(Level::Info).is_none());
        q.error("a", "one more");
        assert_eq!(q.len(), CAP);
        assert!(q.shown().iter().all(|n| n.text != "error 0"));
        q.dismiss_all();
        assert!(q.is_empty());
    }

    #[test]
    fn take_since_takes_only_the_new_errors() {
        let mut q = Notices::default();
        q.error("a", "old");
        let mark = q.mark();
        q.error("b", "new");
        q.error("b", "Warning: careful");
        q.info("b", "done");
        assert_eq!(q.take_since(mark), ["new", "Warning: careful"]);
        assert_eq!(q.len(), 2);
        q.dismiss_what("b");
        assert_eq!(q.errors_text().as_deref(), Some("old"));
    }
}
