//! The seal on certified nets holds at compile time: a `CertifiedNet` cannot be assembled by
//! hand or edited after it was certified, a certificate has no `Default`, and a net edited by
//! hand through `petri::raw` never becomes a certified one. Each case must fail to compile,
//! with the error recorded next to it.

#[test]
fn certified_nets_are_sealed() {
    trybuild::TestCases::new().compile_fail("tests/sealed/*.rs");
}
