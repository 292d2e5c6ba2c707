//! A test's temporary folder. Apart from the rest of `support` (it needs only `tempfile`), so
//! that `hal/tests` can include it too: `#[path = "../../tests/integration/support/temp.rs"]`.
#![allow(dead_code)] // each test uses its own part
#![allow(clippy::unwrap_used)]

use std::path::Path;

/// A new, empty folder `dsloc-{name}-XXXXXX` for one test, removed when dropped. In memory
/// (`/dev/shm`) where there is one, so that rewriting a file costs no file-system journal (the
/// parsers' fuzz cases rewrite one file ~10^5 times), else in the system's temporary folder.
/// The random suffix keeps it apart from every other test's, in this process (the modules of
/// the one integration binary) and in others; `name` only says whose it is.
pub fn temp_dir(name: &str) -> TestDir {
    let make = |parent: &Path| {
        tempfile::Builder::new().prefix(&format!("dsloc-{name}-")).tempdir_in(parent)
    };
    TestDir(make(Path::new("/dev/shm")).or_else(|_| make(&std::env::temp_dir())).unwrap())
}

/// A folder of [`temp_dir`]: a `&Path` where one is wanted (`&dir`, `dir.join(…)`); removed
/// with its contents when dropped, so hold it while it is used (not `temp_dir(…).join(…)`).
#[derive(Debug)]
pub struct TestDir(tempfile::TempDir);

impl TestDir {
    pub fn path(&self) -> &Path {
        self.0.path()
    }
}

impl std::ops::Deref for TestDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for TestDir {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}
