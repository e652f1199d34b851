//! Helpers the library's integration tests share.

pub use testkit::{repo, tmp};
