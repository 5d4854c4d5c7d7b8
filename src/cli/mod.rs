//! Subcommands whose arguments live beside `main.rs`.

pub mod render;
pub mod weather;
