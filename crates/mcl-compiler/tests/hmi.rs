//! The HMI's intervention XML (Fig. 4): comma decimals, the `GraspPlx` spelling, the
//! georeference, and a clear error naming the field for every kind of bad input.

use mcl::hmi::{Georef, HmiError, bindings, parse_intervention, substitute};

const FIG4: &str = include_str!("../../../missions/hmi/fig4_object_recovery.xml");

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
