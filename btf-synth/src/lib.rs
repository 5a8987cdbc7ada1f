//! The built-in procedural material database.
