//! The interpreter of `make pyvenv` (target/pyvenv) for the tests that run Python: a missing
//! venv or package is a failure that says how to fix it, never a skip.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::Command;

/// target/pyvenv's python, once `import {modules}` works in it; `what` names the packages.
pub fn python(modules: &str, what: &str) -> PathBuf {
    let python = super::repo().join("target/pyvenv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run `make pyvenv` (a venv with {what})",
        python.display()
    );
    let check = Command::new(&python).args(["-c", &format!("import {modules}")]).output().unwrap();
    assert!(
        check.status.success(),
        "{what} missing from target/pyvenv: run `make pyvenv`\n{}",
        String::from_utf8_lossy(&check.stderr)
    );
    python
}
