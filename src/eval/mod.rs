//! Evaluation: matching, the A–L table, CLEAR-MOT and identity scores, CDnet pixel scores.

pub mod pixel;
