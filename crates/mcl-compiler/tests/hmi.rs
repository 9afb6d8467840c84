//! The HMI's intervention XML (Fig. 4): comma decimals, the `GraspPlx` spelling, the
//! georeference, and a clear error naming the field for every kind of bad input.

use mcl::hmi::{Georef, HmiError, bindings, parse_intervention, substitute};

const FIG4: &str = include_str!("../../../missions/paper/fig4_object_recovery.xml");

fn g(rot: f64) -> Georef {
    Georef {
        origin_north: 20.0,
        origin_east: -30.0,
        metres_per_pixel: 0.02,
        rotation_deg: rot,
    }
}

#[test]
fn fig4_reads_with_comma_decimals_and_the_papers_spelling() {
    let i = parse_intervention("fig4.xml", FIG4).expect("reads");
    assert_eq!(i.kind, "Object recovery");
    assert_eq!(i.target_size_px, (103.0, 161.0));
    assert_eq!(i.target_centroid_px, (744.0, 372.0));
    assert!((i.target_orientation_deg + 15.2551).abs() < 1e-12);
    assert!((i.grasp_length_px - 76.5310394545899).abs() < 1e-12);
    assert_eq!(i.grasp_points_px, [(715.0, 348.0), (791.0, 357.0)]);
    let b = bindings(&i, &g(0.0));
    assert_eq!(b["OBJECT_X"], "12.56");
    assert_eq!(b["OBJECT_Y"], "-15.12");
    assert!(b["OBJECT_CHARACTERISTICS"].starts_with("width=2.06;height=3.22;"));
}

#[test]
fn rotation_turns_the_image_axes() {
    // Image up towards east: moving right in the image goes south.
    let geo = g(90.0);
    let (n, e) = geo.to_world((100.0, 0.0));
    assert!(
        (n - (20.0 - 2.0)).abs() < 1e-9 && (e + 30.0).abs() < 1e-9,
        "({n}, {e})"
    );
    let (n, e) = geo.to_world((0.0, 100.0));
    assert!(
        (n - 20.0).abs() < 1e-9 && (e - (-30.0 - 2.0)).abs() < 1e-9,
        "({n}, {e})"
    );
}

#[test]
fn to_pixel_undoes_to_world_at_any_rotation() {
    for rot in [0.0, 37.5, 90.0, -140.0] {
        let geo = g(rot);
        for px in [(0.0, 0.0), (123.4, -56.7), (-3.0, 2048.5)] {
            let (n, e) = geo.to_world(px);
            let back = geo.to_pixel(n, e);
            assert!(
                (back.0 - px.0).abs() < 1e-9 && (back.1 - px.1).abs() < 1e-9,
                "{rot}°: {px:?} -> ({n}, {e}) -> {back:?}"
            );
        }
    }
}

#[test]
fn bad_input_names_the_field() {
    let cases = [
        (
            FIG4.replace("<TargetWidth>103</TargetWidth>", ""),
            "missing field <Target/TargetWidth>",
        ),
        (
            FIG4.replace(
                "<TargetWidth>103</TargetWidth>",
                "<TargetWidth>-3</TargetWidth>",
            ),
            "<Target/TargetWidth> = `-3`: must be positive",
        ),
        (
            FIG4.replace("-15,2551", "left"),
            "<Target/TargetOrientation> = `left`: not a number",
        ),
        (
            FIG4.replace("-15,2551", "1.000,5"),
            "more than one decimal separator",
        ),
        (FIG4.replace("-15,2551", "720,5"), "within [-360, 360]"),
        (
            FIG4.replace("<GraspP2y>357</GraspP2y>", "<GraspP2y>-1</GraspP2y>"),
            "pixel coordinates are not negative",
        ),
        (FIG4.replace("</Grasp>", ""), "malformed XML"),
        ("<Root><Target>".to_string(), "never closed"),
    ];
    for (xml, needle) in cases {
        let e = parse_intervention("x.xml", &xml).expect_err(needle);
        assert!(e.to_string().contains(needle), "{needle}: got {e}");
    }
    let mut bad = g(0.0);
    bad.metres_per_pixel = 0.0;
    assert!(matches!(bad.validate(), Err(HmiError::Georef(_))));
}

#[test]
fn substitution_keeps_comments_and_quotes_text() {
    let src = "mission { // go\n  Goto(OBJECT_X, Y); SearchObject(C) }";
    let mut v = std::collections::BTreeMap::new();
    v.insert("OBJECT_X".to_string(), "1.5".to_string());
    v.insert("C".to_string(), "w=\"2\"".to_string());
    let out = substitute(src, &v, |n| n == "C");
    assert_eq!(
        out,
        "mission { // go\n  Goto(1.5, Y); SearchObject(\"w=\\\"2\\\"\") }"
    );
}

#[test]
fn an_intervention_written_reads_back_the_same() {
    let i = parse_intervention("fig4.xml", FIG4).expect("reads");
    let mut j = i.clone();
    j.kind = "Object recovery <&> test".into();
    let xml = mcl::hmi::write_intervention(&j);
    assert_eq!(
        parse_intervention("written.xml", &xml).expect("reads back"),
        j
    );
    assert!(!mcl::hmi::is_survey(&xml));
    // With the target's appearance: written, read back, bound into the characterisation.
    j.appearance = Some("2x2:AAECAw".into());
    let xml = mcl::hmi::write_intervention(&j);
    let k = parse_intervention("written.xml", &xml).expect("reads back");
    assert_eq!(k, j);
    let b = bindings(&k, &g(0.0));
    assert!(
        b["OBJECT_CHARACTERISTICS"].ends_with(";appearance=2x2:AAECAw"),
        "{b:?}"
    );
    // A broken one is refused, naming the field.
    let bad = xml.replace("2x2:AAECAw", "2x2:AA;EC=Aw");
    let e = parse_intervention("bad.xml", &bad).expect_err("refused");
    assert!(e.to_string().contains("Target/TargetAppearance"), "{e}");
}

const SURVEY: &str = include_str!("../../../missions/hmi/survey.xml");

#[test]
fn the_survey_request_binds_the_area_altitude_and_overlap() {
    assert!(mcl::hmi::is_survey(SURVEY));
    let s = mcl::hmi::parse_survey("survey.xml", SURVEY).expect("reads");
    assert_eq!(
        (s.north, s.east, s.altitude, s.overlap),
        ([8.0, 16.0], [-7.0, -1.0], 2.5, 0.5)
    );
    let b = mcl::hmi::survey_bindings(&s);
    assert_eq!(b["NORTH_MIN"], "8");
    assert_eq!(b["EAST_MAX"], "-1");
    assert_eq!(b["SURVEY_ALTITUDE"], "2.5");
    assert_eq!(b["OVERLAP"], "0.5");
    // Written, it reads back the same, and is a survey.
    let xml = mcl::hmi::write_survey(&s);
    assert!(mcl::hmi::is_survey(&xml));
    assert_eq!(
        mcl::hmi::parse_survey("written.xml", &xml).expect("reads"),
        s
    );
}

#[test]
fn a_bad_survey_request_names_the_field_and_why() {
    let with = |area: &str, alt: &str, overlap: &str| {
        format!(
            "<Root><Survey><Area>{area}</Area><Altitude>{alt}</Altitude><Overlap>{overlap}</Overlap></Survey></Root>"
        )
    };
    let ok_area =
        "<NorthMin>0</NorthMin><EastMin>0</EastMin><NorthMax>4</NorthMax><EastMax>4</EastMax>";
    for (xml, field, says) in [
        (
            with(
                "<NorthMin>5</NorthMin><EastMin>0</EastMin><NorthMax>5</NorthMax><EastMax>4</EastMax>",
                "2",
                "0.5",
            ),
            "Area/NorthMax",
            "empty area",
        ),
        (
            with(
                "<NorthMin>0</NorthMin><EastMin>3</EastMin><NorthMax>4</NorthMax><EastMax>1</EastMax>",
                "2",
                "0.5",
            ),
            "Area/EastMax",
            "empty area",
        ),
        (with(ok_area, "0", "0.5"), "Survey/Altitude", "within"),
        (with(ok_area, "2", "0,95"), "Survey/Overlap", "within"),
        (with(ok_area, "2", "half"), "Survey/Overlap", "not a number"),
        (
            with("<NorthMin>0</NorthMin>", "2", "0.5"),
            "Area/NorthMax",
            "",
        ),
    ] {
        let e = mcl::hmi::parse_survey("s.xml", &xml).expect_err("refused");
        let m = e.to_string();
        assert!(m.contains(field) && m.contains(says), "{m}");
    }
    assert!(mcl::hmi::parse_survey("s.xml", "<Root><Survey>").is_err());
}

#[test]
fn the_paper_s_form_has_decimal_commas_in_the_numbers_only_and_reads_back() {
    let mut i = parse_intervention("fig4.xml", FIG4).expect("reads");
    i.kind = "Inspection v2.1".into();
    i.appearance = Some("2x2:AAECAw".into());
    let xml = mcl::hmi::write_intervention_as(&i, mcl::hmi::Decimals::Comma);
    // Fig. 4's numbers, as the paper prints them.
    for line in [
        "<TargetWidth>103</TargetWidth>",
        "<TargetOrientation>-15,2551</TargetOrientation>",
        "<GraspLength>76,5310394545899</GraspLength>",
        "<GraspP1x>715</GraspP1x>",
        "<Type>Inspection v2.1</Type>",
    ] {
        assert!(xml.contains(line), "{line} in {xml}");
    }
    assert_eq!(
        parse_intervention("comma.xml", &xml).expect("reads back"),
        i
    );
    assert_eq!(
        mcl::hmi::write_intervention_as(&i, mcl::hmi::Decimals::Point),
        mcl::hmi::write_intervention(&i)
    );
}

#[test]
fn instantiate_binds_what_the_template_names_and_refuses_a_wrong_type() {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let template = "mission { Goto(OBJECT_X, OBJECT_Y); SearchObject(OBJECT_CHARACTERISTICS, R) }";
    let i = parse_intervention("fig4.xml", FIG4).expect("reads");
    let mut values = bindings(&i, &g(0.0));
    values.insert("R".into(), "3.5".into());
    let done = mcl::hmi::instantiate(template, "from fig4", &values, &catalog).expect("binds");
    assert!(done.source.starts_with("// from fig4\n"), "{}", done.source);
    assert!(
        done.source.contains("Goto(12.56, -15.12)"),
        "{}",
        done.source
    );
    assert_eq!(
        done.bound,
        ["OBJECT_CHARACTERISTICS", "OBJECT_X", "OBJECT_Y", "R"]
    );
    assert!(done.compiled.unbound().is_empty());
    // A number parameter given text: the result does not compile, and says where.
    values.insert("R".into(), "far".into());
    match mcl::hmi::instantiate(template, "h", &values, &catalog) {
        Err(mcl::hmi::InstantiateError::Result {
            source,
            diagnostics,
        }) => {
            assert!(source.contains("far"));
            assert!(
                diagnostics.iter().any(|d| d.code == "E0204"),
                "{diagnostics:?}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    // A template that does not compile is said to be the template's fault.
    assert!(matches!(
        mcl::hmi::instantiate("mission { Goto(1, 2) ", "h", &values, &catalog),
        Err(mcl::hmi::InstantiateError::Template(_))
    ));
}
