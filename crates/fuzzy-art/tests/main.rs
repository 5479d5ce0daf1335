//! Integration tests of the public API (one binary).

#[path = "it/artlib.rs"]
mod artlib;
#[path = "it/hand.rs"]
mod hand;
#[path = "it/persist.rs"]
mod persist;
#[path = "it/reference.rs"]
mod reference;
