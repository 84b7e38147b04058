//! What a viewer needs beside the analysis: decoded frames served from a cache with a budget
//! ([`frames`]) and the timeline as a plain value changed by commands ([`playback`]).

pub mod adjust;
pub mod frames;
pub mod lanes;
pub mod playback;
