//! Third-party parsers behind a panic guard.
//!
//! The glTF and USD crates can panic on malformed input (an index out of
//! bounds in a validation hook, a token index past its table: both found by
//! the fuzz targets). A reader calls them through `caught`, which turns a
//! panic into a refusal naming the file, and marks the thread while it runs
//! so that the command line's panic hook ([`is_caught`]) prints nothing for
//! it: the user sees one error line, not a backtrace.

use std::cell::Cell;

thread_local! {
    static CAUGHT: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f`, turning a panic inside it into `Err(message)`.
pub(crate) fn caught<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    let before = CAUGHT.with(|c| c.replace(true));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CAUGHT.with(|c| c.set(before));
    outcome.map_err(|payload| {
        payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("(no message)")
            .to_string()
    })
}

/// Whether the current thread is inside `caught`: a panic hook that
/// returns early when this holds keeps a caught panic off stderr.
pub fn is_caught() -> bool {
    CAUGHT.with(|c| c.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_its_message_and_the_mark_is_cleared() {
        assert!(!is_caught());
        let r: Result<(), String> = caught(|| {
            assert!(is_caught());
            panic!("index out of bounds")
        });
        assert_eq!(r, Err("index out of bounds".to_string()));
        assert!(!is_caught());
        assert_eq!(caught(|| 7), Ok(7));
    }
}
