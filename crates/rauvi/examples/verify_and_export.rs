//! Compile a mission from a string, read its proof, check it again exhaustively, export the
//! net. `cargo run -p rauvi --example verify_and_export [OUT_DIR]`

use rauvi::petri::export;
use rauvi::petri::{InputMarking, VerifyOptions, verify};
use rauvi::prelude::*;

const MISSION: &str = "mission {
  try { Vehicle(ON); Goto(2.0, 1.0); Surface() }
  catch { WaterLeakage() }
  do { Surface() }
}";

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let catalog = Catalog::builtin()?;
    let compiled = compile_source(MISSION, &catalog, &Default::default()).map_err(|diags| {
        // Where and why, as `rauvi-cli compile` prints it.
        rauvi::mcl::render(&diags, "mission", MISSION, false)
    })?;
    let net = &compiled.net;
    let proof = net.certificate();
    println!(
        "proved by construction: {} ({} tasks, {} structures)",
        proof.is_proved(),
        proof.tasks(),
        proof.structures()
    );
    // A second opinion: every reachable marking, from Begin and from Begin + Abort.
    let report = verify(net.net(), &net.interface(), &VerifyOptions::default());
    println!("proved by exploration: {}", report.is_proved());
    assert!(proof.is_proved() && report.is_proved());

    let out = std::env::args()
        .nth(1)
        .map_or_else(std::env::temp_dir, Into::into);
    let begin = InputMarking::Begin.marking(net.net(), &net.interface());
    std::fs::write(out.join("mission.dot"), export::to_dot(net.net()))?;
    std::fs::write(
        out.join("mission.pnml"),
        export::to_pnml(net.net(), "mission", &begin),
    )?;
    println!("wrote mission.dot and mission.pnml to {}", out.display());
    Ok(())
}
