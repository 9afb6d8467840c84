//! Both directions of the build-time check: good missions build (and the embedded net reads
//! back and verifies), bad ones fail `cargo build` with the compiler's diagnostic.

#[test]
fn build_time_checks() {
    let t = trybuild::TestCases::new();
    t.pass("tests/ui/pass_*.rs");
    t.compile_fail("tests/ui/fail_*.rs");
}
