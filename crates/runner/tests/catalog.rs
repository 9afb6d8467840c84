//! The shipped catalog (`catalog/rauvi.toml`, which the compiler reads) is generated from
//! the primitives' own declarations: the executive's (`mcs::PRIMITIVES`), the vehicle's
//! (`vehicle::PRIMITIVES`) and the arm's (`arm::PRIMITIVES`), each the list its
//! architecture dispatches on. This test fails when the file and the code disagree; run it
//! with `RAUVI_BLESS=1` to write the file from the code (its hand-written preamble, up to
//! the first `[[primitive]]`, is kept).

use std::path::PathBuf;

use mcl::{Catalog, ParamType};
use mission::{Arg, PrimitiveSpec, Subsystem};

fn path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../catalog/rauvi.toml")
}

/// Every declared entry: the executive's, the vehicle's, the arm's.
fn specs() -> Vec<PrimitiveSpec> {
    [mcs::PRIMITIVES, vehicle::PRIMITIVES, arm::PRIMITIVES].concat()
}

/// The catalog file for `specs`, after `preamble`.
fn render(preamble: &str, specs: &[PrimitiveSpec]) -> String {
    let entries: Vec<String> = specs.iter().map(ToString::to_string).collect();
    format!("{preamble}{}", entries.join("\n"))
}

/// The file's hand-written part: everything before the first entry.
fn preamble(file: &str) -> &str {
    file.find("[[primitive]]").map_or(file, |i| &file[..i])
}

/// Where `spec` and the loaded catalog's entry disagree.
fn disagreements(spec: &PrimitiveSpec, catalog: &Catalog) -> Vec<String> {
    let Some(p) = catalog.get(spec.name) else {
        return vec![format!("{}: not in the catalog", spec.name)];
    };
    let mut out = Vec::new();
    let mut check = |what: &str, same: bool| {
        if !same {
            out.push(format!("{}: {what} differs", spec.name));
        }
    };
    check("kind", p.kind.name() == spec.kind);
    check("subsystem", p.subsystem == spec.subsystem);
    check("doc", p.doc == spec.doc);
    check("parameter count", p.params.len() == spec.params.len());
    for (q, s) in p.params.iter().zip(spec.params) {
        check(&format!("`{}`'s name", s.name), q.name == s.name);
        check(&format!("`{}`'s unit", s.name), q.unit.as_deref() == s.unit);
        check(&format!("`{}`'s min", s.name), q.min == s.min);
        check(&format!("`{}`'s max", s.name), q.max == s.max);
        check(
            &format!("`{}`'s default", s.name),
            q.default == s.default.map(Arg::Number),
        );
        let ty = match (&q.ty, s.ty) {
            (ParamType::Number, mission::ParamType::Number)
            | (ParamType::Integer, mission::ParamType::Integer) => true,
            (ParamType::Text, mission::ParamType::Text { keys }) => q.keys == keys,
            (
                ParamType::Enum { values, aliases },
                mission::ParamType::Enum {
                    values: v,
                    aliases: a,
                },
            ) => {
                values == v
                    && aliases.len() == a.len()
                    && a.iter()
                        .all(|(k, t)| aliases.get(*k).is_some_and(|x| x == t))
            }
            _ => false,
        };
        check(&format!("`{}`'s type", s.name), ty);
    }
    out
}

#[test]
fn the_shipped_catalog_is_generated_from_the_primitives() {
    let file = std::fs::read_to_string(path()).expect("catalog/rauvi.toml reads");
    let expected = render(preamble(&file), &specs());
    if file == expected {
        return;
    }
    if std::env::var_os("RAUVI_BLESS").is_some() {
        std::fs::write(path(), &expected).expect("catalog/rauvi.toml writes");
        return;
    }
    let line = file
        .lines()
        .zip(expected.lines())
        .position(|(a, b)| a != b)
        .map_or(file.lines().count().min(expected.lines().count()), |i| i);
    panic!(
        "catalog/rauvi.toml differs from the primitives' declarations at line {}:\n  file: {:?}\n  code: {:?}\nregenerate it with `RAUVI_BLESS=1 cargo test -p rauvi-runner --test catalog`",
        line + 1,
        file.lines().nth(line),
        expected.lines().nth(line),
    );
}

#[test]
fn the_catalog_reads_back_as_declared() {
    let catalog = Catalog::builtin().expect("the builtin catalog loads");
    let specs = specs();
    let wrong: Vec<String> = specs
        .iter()
        .flat_map(|s| disagreements(s, &catalog))
        .collect();
    assert!(wrong.is_empty(), "{wrong:#?}");
    assert_eq!(
        catalog.primitives().len(),
        specs.len(),
        "one declaration per catalog entry, no name twice"
    );
}

#[test]
fn each_architecture_declares_its_own_subsystem() {
    for (specs, subsystem) in [
        (mcs::PRIMITIVES, Subsystem::Executive),
        (vehicle::PRIMITIVES, Subsystem::Vehicle),
        (arm::PRIMITIVES, Subsystem::Arm),
    ] {
        for s in specs {
            assert_eq!(s.subsystem, subsystem, "{}", s.name);
        }
    }
    // What the tasks announce in their hello is their list.
    let names = |s: &[PrimitiveSpec]| s.iter().map(|s| s.name).collect::<Vec<_>>();
    assert_eq!(
        vehicle::VehicleTask::<NoVehicle>::primitives(),
        names(vehicle::PRIMITIVES)
    );
    assert_eq!(arm::ArmTask::<NoArm>::primitives(), names(arm::PRIMITIVES));
}

/// The checks catch what they check: a changed declaration renders to a different file,
/// and a catalog that says otherwise than the code is reported entry by entry.
#[test]
fn a_declaration_that_disagrees_is_caught() {
    let file = std::fs::read_to_string(path()).expect("catalog/rauvi.toml reads");
    let mut specs = specs();
    let goto = specs
        .iter()
        .position(|s| s.name == "Goto")
        .expect("Goto is declared");
    let original = specs[goto];
    specs[goto].doc = "Somewhere else.";
    assert_ne!(render(preamble(&file), &specs), file);

    // A catalog whose Goto has another unit, a Surface of another kind, no AbortMission.
    let text = render(preamble(&file), &self::specs())
        .replacen("unit = \"m\"", "unit = \"ft\"", 1)
        .replace(
            "name = \"Surface\"\nkind = \"action\"",
            "name = \"Surface\"\nkind = \"behaviour\"",
        );
    let text = match text.find("[[primitive]]\nname = \"AbortMission\"") {
        Some(i) => text[..i].to_owned(),
        None => panic!("AbortMission is the last entry"),
    };
    let mut catalog = Catalog::default();
    catalog
        .merge_toml(&text, "<mutated>", None)
        .expect("the mutated catalog loads");
    let wrong: Vec<String> = self::specs()
        .iter()
        .flat_map(|s| disagreements(s, &catalog))
        .collect();
    assert!(
        wrong.iter().any(|w| w.contains("unit differs")),
        "{wrong:?}"
    );
    assert!(
        wrong.iter().any(|w| w == "Surface: kind differs"),
        "{wrong:?}"
    );
    assert!(
        wrong
            .iter()
            .any(|w| w == "AbortMission: not in the catalog"),
        "{wrong:?}"
    );
    assert!(disagreements(&original, &Catalog::builtin().expect("loads")).is_empty());
}

struct NoVehicle;
impl vehicle::VehicleIo for NoVehicle {
    fn now(&self) -> mission::Nanos {
        0
    }
    fn measurements(&mut self, _: &mut Vec<vehicle::Measurement>) {}
    fn set_thrusters(&mut self, _: &[f64]) {}
    fn set_lights(&mut self, _: bool) {}
    fn set_camera(&mut self, _: bool) {}
    fn images(&mut self, _: &mut Vec<vehicle::Image>) {}
}

struct NoArm;
impl arm::ArmIo for NoArm {
    fn readings(&mut self, _: &mut Vec<arm::ArmReading>) {}
    fn set_joint_velocities(&mut self, _: &[f64]) {}
    fn set_jaw_velocity(&mut self, _: f64) {}
}
