//! Synthetic scenes with exact truth (placeholder, filled below).
