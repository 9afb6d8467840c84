// An own catalog and parameters: the mission uses a primitive the built-in catalog does not
// have, and two template parameters the file binds; the certificate comes back with the net.
fn main() {
    let m = mcl_macros::mission!(
        "mission { Goto(X, 0.0); SonarScan(RANGE) }",
        catalog = "../../../../crates/mcl-macros/tests/ui/sonar_catalog.toml",
        params = "../../../../crates/mcl-macros/tests/ui/sonar.params.toml",
    );
    assert!(m.unbound.is_empty());
    assert_eq!(m.tasks, 2);
    let net = m.certified().expect("proved again");
    assert!(net.is_proved());
    assert!(net.net().tasks().iter().any(|t| &*t.primitive == "SonarScan"));
}
