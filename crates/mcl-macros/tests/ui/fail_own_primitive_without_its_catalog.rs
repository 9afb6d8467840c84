// Without the catalog, SonarScan is not a primitive.
fn main() {
    let _m = mcl_macros::mission!("mission { SonarScan(30.0) }", params = "../../../../crates/mcl-macros/tests/ui/sonar.params.toml");
}
