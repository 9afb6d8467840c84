//! Diagnostics: the message next to the offending line, snapshot-tested; independent errors
//! are all reported; every error names where and why.

use std::collections::BTreeMap;

use mcl::{Catalog, compile_source, render};

fn errors(src: &str) -> String {
    let cat = Catalog::builtin().expect("builtin catalog");
    match compile_source(src, &cat, &BTreeMap::new()) {
        Ok(_) => "compiled".into(),
        Err(d) => render(&d, "test.mcl", src, false),
    }
}

fn codes(src: &str) -> Vec<&'static str> {
    let cat = Catalog::builtin().expect("builtin catalog");
    match compile_source(src, &cat, &BTreeMap::new()) {
        Ok(c) => c.warnings.iter().map(|d| d.code).collect(),
        Err(d) => d.iter().map(|d| d.code).collect(),
    }
}

#[test]
fn fig5_as_printed_points_at_the_stray_or_and_says_which_brace_to_move() {
    let src = include_str!("../../../missions/paper/fig5_as_printed.mcl");
    let out = errors(src);
    insta::assert_snapshot!("fig5_as_printed", out);
    assert!(
        out.contains("test.mcl:16:3"),
        "points at the stray `or` on line 16"
    );
    assert!(
        out.contains("move the `}` from line 15"),
        "says which brace to move"
    );
    assert_eq!(codes(src), vec!["E0107"], "one error, no cascade");
}

#[test]
fn unknown_primitive_suggests_the_closest_name() {
    let out = errors("mission { Vehicle(ON); GoTo(1, 2) }");
    insta::assert_snapshot!("unknown_primitive", out);
    assert!(out.contains("did you mean `Goto`?"));
    assert!(out.contains("Goto(x: number [m], y: number [m])"));
}

#[test]
fn wrong_arity_and_type_say_what_the_catalog_expects() {
    let out = errors(
        "mission {\n  Goto(1);\n  Lights(MAYBE_NOT);\n  Vehicle(on);\n  AchieveAltitude(-3)\n}",
    );
    insta::assert_snapshot!("arity_and_types", out);
    assert!(out.contains("`Goto` takes 2 arguments, 1 given"));
    assert!(out.contains("must be one of ON, OFF"));
    assert!(out.contains("must be at least 0 m"));
}

#[test]
fn independent_errors_are_all_reported() {
    let c = codes("mission {\n  Gotoo(1, 2);\n  Lights(ON) Surface();\n  Grasp(1)\n}");
    assert_eq!(c, vec!["E0202", "E0103", "E0203"], "{c:?}");
}

#[test]
fn syntax_errors_name_what_was_expected() {
    for (src, code, needle) in [
        ("Goto(1, 2)", "E0100", "expected `mission`"),
        (
            "mission { Goto(1, 2)",
            "E0102",
            "this block is never closed",
        ),
        ("mission { Goto(1 2) }", "E0100", "expected `,` or `)`"),
        (
            "mission { or { Surface() } }",
            "E0104",
            "`or` without a `parallel`",
        ),
        ("mission { try { Surface() } }", "E0108", "expected `catch`"),
        (
            "mission { parallel { Surface() } or { Grasp() } and { Grasp() } }",
            "E0110",
            "mixed `or` and `and`",
        ),
        (
            "mission { Surface() } Grasp()",
            "E0101",
            "nothing may follow the mission",
        ),
        (
            "mission { /* never closed }",
            "E0001",
            "unterminated comment",
        ),
        ("mission { Lights(\"ON) }", "E0002", "unterminated string"),
        ("mission { Goto(1,5, 2) }", "E0203", "takes 2 arguments"),
        ("mission { Goto(1x, 2) }", "E0003", "is not a number"),
        ("mission { Surface() # }", "E0004", "unexpected character"),
        (
            "mission { while (True()) { Lights(ON) } }",
            "E0201",
            "without waiting for any event",
        ),
    ] {
        let out = errors(src);
        assert!(out.contains(code) && out.contains(needle), "{src}:\n{out}");
    }
}

#[test]
fn a_parameter_used_with_two_types_is_refused() {
    let out = errors("mission { Goto(X, 1); Lights(X) }");
    assert!(out.contains("E0206"), "{out}");
}

#[test]
fn bound_parameters_are_checked_against_their_type() {
    let cat = Catalog::builtin().expect("builtin catalog");
    let src = "mission { Goto(OBJECT_X, 1); Mode(NAV) }";
    let mut b = BTreeMap::new();
    b.insert("OBJECT_X".to_string(), "12.5".to_string());
    b.insert("NAV".to_string(), "DEAD_REACKONING".to_string());
    let c = compile_source(src, &cat, &b).expect("compiles");
    assert!(c.unbound().is_empty());
    let modes: Vec<_> = c
        .net
        .net()
        .tasks()
        .iter()
        .filter(|t| &*t.primitive == "Mode")
        .collect();
    assert_eq!(
        modes[0].args,
        vec![mission::Arg::Symbol("DEAD_RECKONING".into())],
        "the paper's spelling is an alias"
    );
    b.insert("OBJECT_X".to_string(), "twelve".to_string());
    let e = compile_source(src, &cat, &b).expect_err("not a number");
    assert!(e.iter().any(|d| d.code == "E0207"));
}

#[test]
fn the_paper_loop_is_flagged_and_the_corrected_one_is_not() {
    let flawed = include_str!("../../../missions/paper/fig5_brace_fixed.mcl");
    assert!(codes(flawed).contains(&"W0301"));
    let fixed = include_str!("../../../missions/object_recovery.mcl");
    assert!(!codes(fixed).contains(&"W0301"), "{:?}", codes(fixed));
}

#[test]
fn deep_nesting_is_refused_without_overflowing_the_stack() {
    let depth = 5000;
    let src = format!(
        "mission {{ {} Surface() {} }}",
        "parallel { ".repeat(depth),
        "} ".repeat(depth)
    );
    let out = errors(&src);
    assert!(out.contains("E0109"), "{}", &out[..out.len().min(400)]);
}

/// Found by the random-bytes property test: a `\` before a multi-byte character in a string
/// made the lexer slice inside the character.
#[test]
fn regression_backslash_before_multibyte_char_in_string() {
    let out = errors("mission { Lights(\"\\é\") }");
    assert!(out.contains("E0204"), "{out}");
}

#[test]
fn characterisations_are_checked_when_the_mission_compiles() {
    // A literal that is not `key=number;...` with the keys the catalog names.
    let out = errors(r#"mission { SearchObject("garbage") }"#);
    assert!(
        out.contains("E0204") && out.contains("width=…;height=…"),
        "{out}"
    );
    let out = errors(r#"mission { SearchObject("width=103;orientation=5") }"#);
    assert!(out.contains("no height"), "{out}");
    let out = errors(r#"mission { ReshapeHand("length=abc") }"#);
    assert!(out.contains("is not a number"), "{out}");
    // Keys it does not need may be anything (the HMI's grasp points).
    assert_eq!(
        errors(r#"mission { ReshapeHand("length=1.5;p1=(13.04,-15.7);orientation=-15") }"#),
        "compiled"
    );
    assert_eq!(
        errors(r#"mission { SearchObject("width=103;height=161;orientation=-15,2") }"#),
        "compiled"
    );
    // A bound parameter, the same.
    let cat = Catalog::builtin().expect("builtin catalog");
    let src = "mission { SearchObject(OBJECT_CHARACTERISTICS) }";
    let binds = BTreeMap::from([("OBJECT_CHARACTERISTICS".to_owned(), "garbage".to_owned())]);
    let d = compile_source(src, &cat, &binds).expect_err("refused");
    assert_eq!(d[0].code, "E0207");
    assert!(
        d[0].message.contains("is not a `width=…;height=…` list"),
        "{}",
        d[0].message
    );
}

#[test]
fn a_trailing_argument_with_a_default_may_be_left_out() {
    let cat = Catalog::builtin().expect("builtin catalog");
    let c = compile_source(
        r#"mission { SearchObject("width=1;height=2") }"#,
        &cat,
        &BTreeMap::new(),
    )
    .expect("compiles");
    let task = &c.net.net().tasks()[0];
    assert_eq!(task.args.len(), 2, "{:?}", task.args);
    assert_eq!(task.args[1], mission::Arg::Number(2.0));
    // Too many, or too few of the required ones.
    let out = errors(r#"mission { SearchObject("width=1;height=2", 3, 4) }"#);
    assert!(out.contains("takes 1 to 2 arguments, 3 given"), "{out}");
    let out = errors("mission { SearchObject() }");
    assert!(out.contains("takes 1 to 2 arguments, 0 given"), "{out}");
    // A default before a parameter without one, or of the wrong type, is refused.
    let mut cat = Catalog::builtin().expect("builtin catalog");
    let bad = r#"
version = 1
[[primitive]]
name = "Hover"
kind = "action"
subsystem = "vehicle"
params = [{ name = "a", type = "number", default = 1.0 }, { name = "b", type = "number" }]
"#;
    let e = cat.merge_toml(bad, "bad.toml", None).expect_err("refused");
    assert!(
        e.to_string()
            .contains("defaults are for trailing parameters"),
        "{e}"
    );
    let bad = r#"
version = 1
[[primitive]]
name = "Hover"
kind = "action"
subsystem = "vehicle"
params = [{ name = "a", type = "number", min = 0.0, default = -1.0 }]
"#;
    let e = cat.merge_toml(bad, "bad.toml", None).expect_err("refused");
    assert!(
        e.to_string().contains("out of the parameter's range"),
        "{e}"
    );
}

#[test]
fn a_huge_one_line_mission_renders_a_bounded_report() {
    // 1.1 MB of `parallel {` on one line (201 errors): the report names at most 20 and
    // echoes a cut of the line, not the line.
    let src = format!("mission {{ {}\n", "parallel { ".repeat(100_000));
    let out = errors(&src);
    assert!(out.len() < 20_000, "{} bytes", out.len());
    assert!(
        out.contains("more diagnostics"),
        "{}",
        &out[out.len().saturating_sub(300)..]
    );
    assert!(out.contains("cut"), "{}", &out[..out.len().min(600)]);
}
