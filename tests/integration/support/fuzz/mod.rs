//! Generated bad input for the parsers that read the outside world (issue 17): the case count
//! every parser's properties share, byte edits of a valid input ([`bytes`]), line edits of a
//! valid text and the bad values they splice in ([`text`]), the keys of a TOML text
//! ([`toml_keys`]). `crate::support::fuzz` here; in `hal/tests` (which
//! do not depend on `dsloc`) `#[path = "../../tests/integration/support/fuzz/mod.rs"] mod fuzz;`.
//!
//! Each parser runs at least [`parser_cases`] cases in all (10^5, or `DSLOC_FUZZ_CASES`; `make
//! fuzz` sets it large), split over its properties by their shares (which may add up to more
//! than 1, for a property worth more cases):
//!
//! ```ignore
//! proptest! {
//!     // This block's properties run 40 % of the parser's cases each; failures are saved
//!     // to proptest-regressions/tests/parse_world.txt and replayed first on the next run.
//!     #![proptest_config(fuzz::config("parse_world", 0.4))]
//!     #[test]
//!     fn edited_bytes_give_a_named_error(edits in fuzz::edits(4)) {
//!         let (bytes, first) = fuzz::apply(WORLD.as_bytes(), &edits);
//!         ...
//!     }
//! }
//! ```
//!
//! Each case must be cheap (tens of µs): build valid fixtures once per test, not per case, and
//! write files with [`overwrite`] into a `temp_dir` (`support/temp.rs`: in memory).
#![allow(dead_code, unused_imports)] // each test file uses its own part
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::test_runner::{Config, FileFailurePersistence};
use std::io::Write;
use std::path::Path;

pub mod bytes;
pub mod text;
pub mod toml_keys;

pub use bytes::{apply, edits, line_at, Edit};
pub use text::{bad_value, crlf, edit_line, line_edit, replace_line, replace_lines, LineEdit};
pub use toml_keys::{toml_outline, within, TomlKey, TomlOutline};

/// Cases per parser in `make test`.
pub const DEFAULT_PARSER_CASES: u32 = 100_000;

/// The environment variable that sets the cases per parser (`make fuzz`).
pub const CASES_VAR: &str = "DSLOC_FUZZ_CASES";

/// Cases per parser: `DSLOC_FUZZ_CASES` when set, else [`DEFAULT_PARSER_CASES`].
pub fn parser_cases() -> u32 {
    match std::env::var(CASES_VAR) {
        Ok(text) => text.trim().parse().unwrap_or_else(|_| {
            panic!("{CASES_VAR}={text:?}: expected a whole number of cases per parser")
        }),
        Err(_) => DEFAULT_PARSER_CASES,
    }
}

/// The configuration of a property that runs `share` of its parser's cases (at least one),
/// saving failures to `proptest-regressions/tests/{name}.txt` in the package (the test's
/// working directory), which the next run replays first.
pub fn config(name: &str, share: f64) -> Config {
    let cases = ((f64::from(parser_cases()) * share).ceil() as u32).max(1);
    let file: &'static str = Box::leak(format!("proptest-regressions/tests/{name}.txt").into());
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(file))),
        // Shrinking a 10^5-case failure to its smallest input is worth a little time.
        max_shrink_iters: 4096,
        ..Config::default()
    }
}

/// Replace the contents of `path` with `bytes`, writing in place: truncating a file to zero
/// and rewriting it costs ~10× more on ext4 than the parse of a small input.
pub fn overwrite(path: &Path, bytes: &[u8]) {
    let mut file =
        std::fs::OpenOptions::new().write(true).create(true).truncate(false).open(path).unwrap();
    file.write_all(bytes).unwrap();
    file.set_len(bytes.len() as u64).unwrap();
}
