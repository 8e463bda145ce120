//! The app, driven headlessly through its real UI with egui_kittest (no display, no GPU): one test
//! binary, its tests split by area over a shared harness.
#![cfg(feature = "gui")]

mod editing;
mod files;
mod harness;
mod layout;
mod monkey;
mod replay;
mod walks;
mod windows;
