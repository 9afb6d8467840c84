//! The `main` of a test binary whose tests start child processes (feature `test-harness`).
//!
//! Such a binary is `harness = false`: run by `cargo test`, [`main`] runs its test list with
//! libtest's interface (filters, `--list`, parallel threads); run again by
//! [`Domain::child`](crate::Domain::child) with a role, it plays that role and nothing else,
//! so a child is never counted as a passing test. A test must be in the list: a `#[test]`
//! attribute does nothing in these binaries.

use crate::Domain;

/// A named function: a test, or a child role.
pub type Named = (&'static str, fn());

/// Plays the child role this process was given, or runs `tests`; exits with their verdict.
pub fn main(roles: &[Named], tests: &[Named]) -> ! {
    if let Some(role) = Domain::child_role() {
        match roles.iter().find(|(name, _)| *name == role) {
            Some((_, play)) => {
                play();
                std::process::exit(0)
            }
            None => {
                eprintln!("no child role `{role}` in this test binary");
                std::process::exit(2)
            }
        }
    }
    let trials = tests
        .iter()
        .map(|&(name, test)| {
            libtest_mimic::Trial::test(name, move || {
                test();
                Ok(())
            })
        })
        .collect();
    libtest_mimic::run(&libtest_mimic::Arguments::from_args(), trials).exit()
}
