//! A small renderer for BTFs.
