//! The timeline as a plain value: the current frame, playing or not, speed, loop. Changed only
//! through [`TimeCommand`]s; time advances by a `dt` passed in, never read from a clock, so
//! playback is testable without a UI.

/// Playback speeds offered, as multiples of the clip's frame rate.
pub const SPEEDS: [f64; 6] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0];

/// What the user can ask of the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeCommand {
    TogglePlay,
    Play,
    Pause,
    /// Step by this many frames (negative: back); pauses.
    Step(i64),
    /// Go to a 0-based frame index (clamped).
    Seek(usize),
    First,
    Last,
    SetSpeed(f64),
    Faster,
    Slower,
    ToggleLoop,
}

/// The state of the timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeControl {
    /// 0-based index of the current frame.
    pub frame_idx: usize,
    pub frame_count: usize,
    pub playing: bool,
    pub speed: f64,
    pub looping: bool,
    /// Frames per second of the clip (25 when unknown).
    pub fps: f64,
    /// Fraction of a frame accumulated while playing.
    carry: f64,
}

impl TimeControl {
    pub fn new(frame_count: usize, fps: Option<f64>) -> Self {
        Self {
            frame_idx: 0,
            frame_count,
            playing: false,
            speed: 1.0,
            looping: false,
            fps: fps.unwrap_or(25.0),
            carry: 0.0,
        }
    }

    /// The clip turned out to have `frame_count` frames (a truncated file whose header says
    /// more): the current frame is kept within them, and playback stops at the new end.
    pub fn set_frame_count(&mut self, frame_count: usize) {
        self.frame_count = frame_count.max(1);
        if self.frame_idx > self.last_idx() {
            self.frame_idx = self.last_idx();
            self.carry = 0.0;
        }
        if self.frame_idx == self.last_idx() && !self.looping {
            self.playing = false;
        }
    }

    fn last_idx(&self) -> usize {
        self.frame_count.saturating_sub(1)
    }

    /// Applies a command.
    pub fn apply(&mut self, cmd: TimeCommand) {
        match cmd {
            TimeCommand::TogglePlay => {
                if !self.playing && self.frame_idx >= self.last_idx() && !self.looping {
                    self.frame_idx = 0; // play again from the start
                }
                self.playing = !self.playing;
                self.carry = 0.0;
            }
            TimeCommand::Play => self.playing = true,
            TimeCommand::Pause => self.playing = false,
            TimeCommand::Step(n) => {
                self.playing = false;
                let k = self.frame_idx as i64 + n;
                self.frame_idx = k.clamp(0, self.last_idx() as i64) as usize;
            }
            TimeCommand::Seek(k) => self.frame_idx = k.min(self.last_idx()),
            TimeCommand::First => self.frame_idx = 0,
            TimeCommand::Last => self.frame_idx = self.last_idx(),
            TimeCommand::SetSpeed(s) => self.speed = s.clamp(SPEEDS[0], SPEEDS[SPEEDS.len() - 1]),
            TimeCommand::Faster => {
                self.speed = SPEEDS
                    .iter()
                    .copied()
                    .find(|&s| s > self.speed + 1e-9)
                    .unwrap_or(self.speed)
            }
            TimeCommand::Slower => {
                self.speed = SPEEDS
                    .iter()
                    .rev()
                    .copied()
                    .find(|&s| s < self.speed - 1e-9)
                    .unwrap_or(self.speed)
            }
            TimeCommand::ToggleLoop => self.looping = !self.looping,
        }
    }

    /// Advances playback by `dt_secs` of wall time. Returns whether the frame changed.
    /// At most `max_frames` frames are skipped in one call (so a slow frame does not jump far).
    pub fn advance(&mut self, dt_secs: f64, max_frames: usize) -> bool {
        if !self.playing || self.frame_count == 0 {
            return false;
        }
        self.carry += dt_secs * self.fps * self.speed;
        let steps = (self.carry.floor() as usize).min(max_frames.max(1));
        if steps == 0 {
            return false;
        }
        self.carry -= self.carry.floor();
        let before = self.frame_idx;
        let target = self.frame_idx + steps;
        if target > self.last_idx() {
            if self.looping {
                self.frame_idx = (target - self.last_idx() - 1) % self.frame_count.max(1);
            } else {
                self.frame_idx = self.last_idx();
                self.playing = false;
            }
        } else {
            self.frame_idx = target;
        }
        self.frame_idx != before
    }

    /// Seconds from the start of the clip to the current frame.
    pub fn time_secs(&self) -> f64 {
        self.frame_idx as f64 / self.fps
    }

    /// The 1-based frame number users see.
    pub fn frame_no(&self) -> usize {
        self.frame_idx + 1
    }
}

/// "m:ss.cc" for a number of seconds.
pub fn format_time(secs: f64) -> String {
    let m = (secs / 60.0).floor();
    format!("{}:{:05.2}", m as u64, secs - m * 60.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shorter_clip_than_announced_keeps_the_frame_within_it() {
        let mut t = TimeControl::new(795, Some(25.0));
        t.apply(TimeCommand::Seek(419));
        t.apply(TimeCommand::TogglePlay);
        t.set_frame_count(16);
        assert_eq!((t.frame_idx, t.frame_count, t.playing), (15, 16, false));
        t.apply(TimeCommand::Seek(400));
        assert_eq!(t.frame_idx, 15);
        t.apply(TimeCommand::Seek(3));
        t.set_frame_count(16);
        assert_eq!(t.frame_idx, 3);
    }

    #[test]
    fn stepping_and_seeking_clamp_and_pause() {
        let mut t = TimeControl::new(100, Some(25.0));
        t.apply(TimeCommand::Play);
        t.apply(TimeCommand::Step(10));
        assert_eq!((t.frame_idx, t.playing), (10, false));
        t.apply(TimeCommand::Step(-50));
        assert_eq!(t.frame_idx, 0);
        t.apply(TimeCommand::Seek(1000));
        assert_eq!(t.frame_idx, 99);
        t.apply(TimeCommand::First);
        assert_eq!(t.frame_no(), 1);
        t.apply(TimeCommand::Last);
        assert_eq!(t.frame_no(), 100);
    }

    #[test]
    fn playing_advances_by_fps_times_speed() {
        let mut t = TimeControl::new(100, Some(25.0));
        t.apply(TimeCommand::TogglePlay);
        assert!(t.advance(0.2, 100)); // 5 frames
        assert_eq!(t.frame_idx, 5);
        t.apply(TimeCommand::SetSpeed(2.0));
        t.advance(0.2, 100);
        assert_eq!(t.frame_idx, 15);
        t.apply(TimeCommand::SetSpeed(0.25));
        assert!(!t.advance(0.1, 100)); // 0.625 of a frame
        assert!(t.advance(0.1, 100)); // 1.25 in all
        assert_eq!(t.frame_idx, 16);
    }

    #[test]
    fn end_stops_or_loops() {
        let mut t = TimeControl::new(10, Some(10.0));
        t.apply(TimeCommand::Seek(8));
        t.apply(TimeCommand::Play);
        t.advance(0.5, 100);
        assert_eq!((t.frame_idx, t.playing), (9, false));
        t.apply(TimeCommand::TogglePlay); // at the end: starts over
        assert_eq!((t.frame_idx, t.playing), (0, true));
        t.apply(TimeCommand::ToggleLoop);
        t.apply(TimeCommand::Seek(8));
        t.advance(0.3, 100); // 8 + 3 = 11 → wraps to 1
        assert_eq!((t.frame_idx, t.playing), (1, true));
    }

    #[test]
    fn speeds_step_through_the_list() {
        let mut t = TimeControl::new(10, None);
        assert_eq!(t.fps, 25.0);
        t.apply(TimeCommand::Faster);
        assert_eq!(t.speed, 2.0);
        for _ in 0..10 {
            t.apply(TimeCommand::Faster);
        }
        assert_eq!(t.speed, 8.0);
        for _ in 0..10 {
            t.apply(TimeCommand::Slower);
        }
        assert_eq!(t.speed, 0.25);
        assert_eq!(format_time(75.5), "1:15.50");
    }
}
