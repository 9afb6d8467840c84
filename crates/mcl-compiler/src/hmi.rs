//! The HMI's intervention description (Fig. 4 of the paper: target centroid, size and
//! orientation, grasp points, in mosaic pixels, with comma decimal separators) and its
//! instantiation into a concrete mission from a template.

use std::collections::BTreeMap;

use quick_xml::Reader;
use quick_xml::events::Event;
use serde::Deserialize;

use crate::lexer::{Tok, lex};

/// Why an HMI file or georeference could not be used.
#[derive(Debug, thiserror::Error)]
pub enum HmiError {
    /// Not well-formed XML.
    #[error("{file}: malformed XML at byte {pos}: {msg}")]
    Xml {
        /// The file.
        file: String,
        /// Byte offset.
        pos: u64,
        /// What the parser said.
        msg: String,
    },
    /// A field is missing.
    #[error("{file}: missing field <{field}>")]
    Missing {
        /// The file.
        file: String,
        /// The field, e.g. `Target/TargetWidth`.
        field: String,
    },
    /// A field has a bad value.
    #[error("{file}: field <{field}> = `{value}`: {why}")]
    BadValue {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// Its text.
        value: String,
        /// What is wrong.
        why: String,
    },
    /// The georeference is wrong.
    #[error("georeference: {0}")]
    Georef(String),
}

/// The intervention as the HMI describes it, in mosaic pixels and degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct Intervention {
    /// `Intervention/Type`, e.g. `Object recovery`.
    pub kind: String,
    /// Target width and height (px).
    pub target_size_px: (f64, f64),
    /// Target centroid (px; x right, y down).
    pub target_centroid_px: (f64, f64),
    /// Target orientation (degrees, image frame).
    pub target_orientation_deg: f64,
    /// Grasp length (px).
    pub grasp_length_px: f64,
    /// Grasp points 1 and 2 (px).
    pub grasp_points_px: [(f64, f64); 2],
    /// `Target/TargetAppearance` (our extension of Fig. 4, optional): the target's grey
    /// levels on a grid in its own frame, cropped from the mosaic, as
    /// `ALONGxACROSS:BASE64` (`vision::Appearance`); `SearchObject` compares the camera's
    /// candidates with it.
    pub appearance: Option<String>,
}

/// How mosaic pixels map to the mission frame (north, east in metres).
#[derive(Clone, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Georef {
    /// North of pixel (0, 0), m.
    pub origin_north: f64,
    /// East of pixel (0, 0), m.
    pub origin_east: f64,
    /// Pixel size, m.
    pub metres_per_pixel: f64,
    /// Clockwise angle from north to the image's up direction, degrees.
    #[serde(default)]
    pub rotation_deg: f64,
}

impl Georef {
    /// Reads a georeference file's TOML (`rauvi-cli mosaic` writes it) and checks it; `file`
    /// names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Georef, HmiError> {
        let g: Georef =
            toml::from_str(text).map_err(|e| HmiError::Georef(format!("{file}: {e}")))?;
        g.validate()?;
        Ok(g)
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), HmiError> {
        let all = [
            self.origin_north,
            self.origin_east,
            self.metres_per_pixel,
            self.rotation_deg,
        ];
        if all.iter().any(|x| !x.is_finite()) {
            return Err(HmiError::Georef(
                "every value must be a finite number".into(),
            ));
        }
        if self.metres_per_pixel <= 0.0 {
            return Err(HmiError::Georef(format!(
                "metres_per_pixel must be positive, got {}",
                self.metres_per_pixel
            )));
        }
        Ok(())
    }

    /// Pixel (x right, y down) to (north, east).
    pub fn to_world(&self, px: (f64, f64)) -> (f64, f64) {
        let right = px.0 * self.metres_per_pixel;
        let up = -px.1 * self.metres_per_pixel;
        let (s, c) = self.rotation_deg.to_radians().sin_cos();
        (
            self.origin_north + up * c - right * s,
            self.origin_east + up * s + right * c,
        )
    }

    /// (north, east) to pixel (x right, y down): the inverse of [`Georef::to_world`].
    pub fn to_pixel(&self, north: f64, east: f64) -> (f64, f64) {
        let (dn, de) = (north - self.origin_north, east - self.origin_east);
        let (s, c) = self.rotation_deg.to_radians().sin_cos();
        let up = dn * c + de * s;
        let right = -dn * s + de * c;
        (right / self.metres_per_pixel, -up / self.metres_per_pixel)
    }
}

/// Parses a number written with `.` or `,` as decimal separator.
fn number(file: &str, field: &str, text: &str) -> Result<f64, HmiError> {
    let t = text.trim();
    let bad = |why: &str| HmiError::BadValue {
        file: file.into(),
        field: field.into(),
        value: t.into(),
        why: why.into(),
    };
    if t.matches(',').count() + t.matches('.').count() > 1 {
        return Err(bad(
            "more than one decimal separator (thousands separators are not accepted)",
        ));
    }
    match t.replace(',', ".").parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(bad("not a number")),
    }
}

/// The text of every element of an HMI XML, keyed `Parent/Child` (the first of each).
fn fields(file: &str, xml: &str) -> Result<BTreeMap<String, String>, HmiError> {
    let mut r = Reader::from_str(xml);
    let mut path: Vec<String> = Vec::new();
    let mut fields: BTreeMap<String, String> = BTreeMap::new();
    let mut text = String::new();
    loop {
        let ev = r.read_event().map_err(|e| HmiError::Xml {
            file: file.into(),
            pos: r.buffer_position(),
            msg: e.to_string(),
        })?;
        match ev {
            Event::Start(e) => {
                path.push(String::from_utf8_lossy(e.local_name().as_ref()).into_owned());
                text.clear();
            }
            Event::Text(t) => {
                let s = t.decode().map_err(|e| HmiError::Xml {
                    file: file.into(),
                    pos: r.buffer_position(),
                    msg: e.to_string(),
                })?;
                text.push_str(&s);
            }
            Event::GeneralRef(g) => {
                let name = g.decode().map_err(|e| HmiError::Xml {
                    file: file.into(),
                    pos: r.buffer_position(),
                    msg: e.to_string(),
                })?;
                let ent = format!("&{name};");
                let s = quick_xml::escape::unescape(&ent).map_err(|e| HmiError::Xml {
                    file: file.into(),
                    pos: r.buffer_position(),
                    msg: e.to_string(),
                })?;
                text.push_str(&s);
            }
            Event::End(_) => {
                if path.len() >= 2 {
                    let key = path[path.len() - 2..].join("/");
                    fields.entry(key).or_insert_with(|| text.trim().to_string());
                }
                path.pop();
                text.clear();
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !path.is_empty() {
        return Err(HmiError::Xml {
            file: file.into(),
            pos: r.buffer_position(),
            msg: format!("<{}> is never closed", path.join("/")),
        });
    }
    Ok(fields)
}

/// Reads the HMI's XML.
pub fn parse_intervention(file: &str, xml: &str) -> Result<Intervention, HmiError> {
    let fields = fields(file, xml)?;
    let get = |field: &str| {
        fields.get(field).cloned().ok_or_else(|| HmiError::Missing {
            file: file.into(),
            field: field.into(),
        })
    };
    let num = |field: &str| -> Result<f64, HmiError> { number(file, field, &get(field)?) };
    let positive = |field: &str| -> Result<f64, HmiError> {
        let x = num(field)?;
        if x <= 0.0 {
            return Err(HmiError::BadValue {
                file: file.into(),
                field: field.into(),
                value: x.to_string(),
                why: "must be positive".into(),
            });
        }
        Ok(x)
    };
    let pixel = |field: &str| -> Result<f64, HmiError> {
        let x = num(field)?;
        if x < 0.0 {
            return Err(HmiError::BadValue {
                file: file.into(),
                field: field.into(),
                value: x.to_string(),
                why: "pixel coordinates are not negative".into(),
            });
        }
        Ok(x)
    };
    // The paper's HMI writes `GraspPlx` (a lower-case L for the digit 1); accept both.
    let grasp1 = |axis: char| -> Result<f64, HmiError> {
        let l = format!("Grasp/GraspPl{axis}");
        let one = format!("Grasp/GraspP1{axis}");
        if fields.contains_key(&l) {
            pixel(&l)
        } else {
            pixel(&one)
        }
    };
    // Fields are checked in document order, so the first error is the first bad field.
    let kind = get("Intervention/Type")?;
    let target_size_px = (
        positive("Target/TargetWidth")?,
        positive("Target/TargetHeight")?,
    );
    let target_centroid_px = (
        pixel("Target/TargetXCentroid")?,
        pixel("Target/TargetYCentroid")?,
    );
    let orientation = num("Target/TargetOrientation")?;
    if orientation.abs() > 360.0 {
        return Err(HmiError::BadValue {
            file: file.into(),
            field: "Target/TargetOrientation".into(),
            value: orientation.to_string(),
            why: "an orientation in degrees lies within [-360, 360]".into(),
        });
    }
    let appearance = match fields.get("Target/TargetAppearance") {
        None => None,
        Some(a) => {
            let a = a.trim();
            let shape = a.split_once(':').is_some_and(|(dims, data)| {
                dims.split_once('x')
                    .is_some_and(|(m, n)| m.parse::<u8>().is_ok() && n.parse::<u8>().is_ok())
                    && !data.is_empty()
                    && data
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '+' || c == '/')
            });
            if !shape {
                return Err(HmiError::BadValue {
                    file: file.into(),
                    field: "Target/TargetAppearance".into(),
                    value: a.chars().take(40).collect(),
                    why: "an appearance is ALONGxACROSS:BASE64 (rauvi-cli target writes it)".into(),
                });
            }
            Some(a.to_owned())
        }
    };
    Ok(Intervention {
        kind,
        target_size_px,
        target_centroid_px,
        target_orientation_deg: orientation,
        appearance,
        grasp_length_px: positive("Grasp/GraspLength")?,
        grasp_points_px: [
            (grasp1('x')?, grasp1('y')?),
            (pixel("Grasp/GraspP2x")?, pixel("Grasp/GraspP2y")?),
        ],
    })
}

/// How far the visual inspection's viewpoints are from the target's edge (m).
pub const VIEW_STANDOFF: f64 = 1.0;

/// The template parameters an intervention defines: `OBJECT_X`, `OBJECT_Y` (m, mission
/// frame), `OBJECT_CHARACTERISTICS` and `HAND_CHARACTERISTICS` (text, metres and degrees in
/// the mission frame), and `VIEW1_X` … `VIEW4_Y`, four viewpoints around the target (ahead,
/// right, behind, left of its long axis, [`VIEW_STANDOFF`] beyond its half-length) for
/// templates that look at it from several sides. A template binds the ones it names.
pub fn bindings(i: &Intervention, g: &Georef) -> BTreeMap<String, String> {
    let (n, e) = g.to_world(i.target_centroid_px);
    let m = g.metres_per_pixel;
    let yaw = i.target_orientation_deg + g.rotation_deg;
    let (p1, p2) = (
        g.to_world(i.grasp_points_px[0]),
        g.to_world(i.grasp_points_px[1]),
    );
    let r = |x: f64| (x * 1e4).round() / 1e4;
    let mut b = BTreeMap::new();
    b.insert("OBJECT_X".into(), r(n).to_string());
    b.insert("OBJECT_Y".into(), r(e).to_string());
    b.insert(
        "OBJECT_CHARACTERISTICS".into(),
        format!(
            "width={};height={};orientation={}{}",
            r(i.target_size_px.0 * m),
            r(i.target_size_px.1 * m),
            r(yaw),
            i.appearance
                .as_ref()
                .map_or(String::new(), |a| format!(";appearance={a}"))
        ),
    );
    // The visual inspection's viewpoints: ahead of, right of, behind and left of the target
    // (its long axis' direction first), `VIEW_STANDOFF` m plus half its length from its
    // centroid, so the camera sees it from four sides and the vehicle arrives at each on a
    // different heading.
    let (s, c) = yaw.to_radians().sin_cos();
    let standoff = VIEW_STANDOFF + i.target_size_px.0.max(i.target_size_px.1) * m / 2.0;
    for (k, (dn, de)) in [(c, s), (-s, c), (-c, -s), (s, -c)].into_iter().enumerate() {
        b.insert(format!("VIEW{}_X", k + 1), r(n + standoff * dn).to_string());
        b.insert(format!("VIEW{}_Y", k + 1), r(e + standoff * de).to_string());
    }
    b.insert(
        "HAND_CHARACTERISTICS".into(),
        format!(
            "length={};p1=({},{});p2=({},{});orientation={}",
            r(i.grasp_length_px * m),
            r(p1.0),
            r(p1.1),
            r(p2.0),
            r(p2.1),
            r(yaw)
        ),
    );
    b
}

/// The HMI's survey request: the area to survey (a rectangle in the mission frame), the
/// altitude and the overlap between neighbouring tracks.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyRequest {
    /// North `[min, max]` (m).
    pub north: [f64; 2],
    /// East `[min, max]` (m).
    pub east: [f64; 2],
    /// Altitude above the seabed (m).
    pub altitude: f64,
    /// Overlap of neighbouring tracks' footprints (0..0.9).
    pub overlap: f64,
}

/// Whether an HMI XML is a survey request (it has a `<Survey>` element) rather than an
/// intervention (Fig. 4).
pub fn is_survey(xml: &str) -> bool {
    let mut r = Reader::from_str(xml);
    loop {
        match r.read_event() {
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) if e.local_name().as_ref() == b"Survey" => {
                return true;
            }
            Ok(Event::Eof) | Err(_) => return false,
            _ => {}
        }
    }
}

/// Reads the HMI's survey XML:
/// `<Root><Survey><Area><NorthMin/><EastMin/><NorthMax/><EastMax/></Area><Altitude/><Overlap/></Survey></Root>`
/// (metres in the mission frame; `,` or `.` as decimal separator).
pub fn parse_survey(file: &str, xml: &str) -> Result<SurveyRequest, HmiError> {
    let fields = fields(file, xml)?;
    let num = |field: &str| -> Result<f64, HmiError> {
        let text = fields.get(field).ok_or_else(|| HmiError::Missing {
            file: file.into(),
            field: field.into(),
        })?;
        number(file, field, text)
    };
    let bad = |field: &str, value: f64, why: &str| HmiError::BadValue {
        file: file.into(),
        field: field.into(),
        value: value.to_string(),
        why: why.into(),
    };
    let north = [num("Area/NorthMin")?, num("Area/NorthMax")?];
    let east = [num("Area/EastMin")?, num("Area/EastMax")?];
    if north[1] <= north[0] {
        return Err(bad(
            "Area/NorthMax",
            north[1],
            "an empty area: NorthMax must be above NorthMin",
        ));
    }
    if east[1] <= east[0] {
        return Err(bad(
            "Area/EastMax",
            east[1],
            "an empty area: EastMax must be above EastMin",
        ));
    }
    let altitude = num("Survey/Altitude")?;
    if !(0.1..=50.0).contains(&altitude) {
        return Err(bad(
            "Survey/Altitude",
            altitude,
            "must be within [0.1, 50] m",
        ));
    }
    let overlap = num("Survey/Overlap")?;
    if !(0.0..=0.9).contains(&overlap) {
        return Err(bad("Survey/Overlap", overlap, "must be within [0, 0.9]"));
    }
    Ok(SurveyRequest {
        north,
        east,
        altitude,
        overlap,
    })
}

/// The survey request as the HMI writes it (what [`parse_survey`] reads).
pub fn write_survey(s: &SurveyRequest) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Root>\n  <Survey>\n    <Area>\n      <NorthMin>{}</NorthMin>\n      <EastMin>{}</EastMin>\n      <NorthMax>{}</NorthMax>\n      <EastMax>{}</EastMax>\n    </Area>\n    <Altitude>{}</Altitude>\n    <Overlap>{}</Overlap>\n  </Survey>\n</Root>\n",
        s.north[0], s.east[0], s.north[1], s.east[1], s.altitude, s.overlap
    )
}

/// The template parameters a survey request defines: `NORTH_MIN`, `EAST_MIN`, `NORTH_MAX`,
/// `EAST_MAX`, `SURVEY_ALTITUDE`, `OVERLAP`.
pub fn survey_bindings(s: &SurveyRequest) -> BTreeMap<String, String> {
    [
        ("NORTH_MIN", s.north[0]),
        ("EAST_MIN", s.east[0]),
        ("NORTH_MAX", s.north[1]),
        ("EAST_MAX", s.east[1]),
        ("SURVEY_ALTITUDE", s.altitude),
        ("OVERLAP", s.overlap),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect()
}

/// The intervention as the HMI writes it (the XML of Fig. 4), with `.` decimals (what
/// `rauvi-cli target` writes); [`write_intervention_as`] chooses the separator.
pub fn write_intervention(i: &Intervention) -> String {
    write_intervention_as(i, Decimals::Point)
}

/// The intervention as the HMI writes it (the XML of Fig. 4), numbers in Rust's shortest
/// form that reads back exactly, with the given decimal separator.
pub fn write_intervention_as(i: &Intervention, decimals: Decimals) -> String {
    let n = |x: f64| match decimals {
        Decimals::Point => x.to_string(),
        Decimals::Comma => x.to_string().replace('.', ","),
    };
    let esc = |t: &str| quick_xml::escape::escape(t).into_owned();
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Root>\n  <Intervention>\n    <Type>{}</Type>\n  </Intervention>\n  <Target>\n    <TargetWidth>{}</TargetWidth>\n    <TargetHeight>{}</TargetHeight>\n    <TargetXCentroid>{}</TargetXCentroid>\n    <TargetYCentroid>{}</TargetYCentroid>\n    <TargetOrientation>{}</TargetOrientation>\n{}  </Target>\n  <Grasp>\n    <GraspLength>{}</GraspLength>\n    <GraspP1x>{}</GraspP1x>\n    <GraspP1y>{}</GraspP1y>\n    <GraspP2x>{}</GraspP2x>\n    <GraspP2y>{}</GraspP2y>\n  </Grasp>\n</Root>\n",
        esc(&i.kind),
        n(i.target_size_px.0),
        n(i.target_size_px.1),
        n(i.target_centroid_px.0),
        n(i.target_centroid_px.1),
        n(i.target_orientation_deg),
        i.appearance.as_ref().map_or(String::new(), |a| format!(
            "    <TargetAppearance>{}</TargetAppearance>\n",
            esc(a)
        )),
        n(i.grasp_length_px),
        n(i.grasp_points_px[0].0),
        n(i.grasp_points_px[0].1),
        n(i.grasp_points_px[1].0),
        n(i.grasp_points_px[1].1),
    )
}

/// Replaces every bound parameter of `src` by its value, keeping comments and layout;
/// `kind_of` tells whether a parameter is text (quoted) or a number/symbol (as is).
pub fn substitute(
    src: &str,
    values: &BTreeMap<String, String>,
    is_text: impl Fn(&str) -> bool,
) -> String {
    let mut diags = Vec::new();
    let toks = lex(src, &mut diags);
    let mut out = String::with_capacity(src.len());
    let mut last = 0usize;
    for t in toks {
        if let Tok::Ident(name) = &t.tok
            && let Some(v) = values.get(name)
        {
            out.push_str(&src[last..t.span.start as usize]);
            if is_text(name) {
                out.push('"');
                out.push_str(&v.replace('\\', "\\\\").replace('"', "\\\""));
                out.push('"');
            } else {
                out.push_str(v);
            }
            last = t.span.end as usize;
        }
    }
    out.push_str(&src[last..]);
    out
}

/// How [`write_intervention_as`] writes numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decimals {
    /// `76.5310` — what `rauvi-cli target` writes.
    Point,
    /// `76,5310` — the paper's form (Fig. 4: the HMI of the paper wrote decimal commas).
    Comma,
}

/// A template instantiated with an HMI's values ([`instantiate`]).
#[derive(Debug)]
pub struct Instantiated {
    /// The mission's source: a header comment, then the template with its parameters
    /// replaced (comments and layout kept).
    pub source: String,
    /// The parameters bound.
    pub bound: Vec<String>,
    /// The instantiated mission, compiled and proved.
    pub compiled: crate::Compiled,
}

/// Why a template could not be instantiated.
#[derive(Debug)]
pub enum InstantiateError {
    /// The template itself does not compile.
    Template(Vec<crate::Diagnostic>),
    /// The instantiated mission does not compile (a value of the wrong type).
    Result {
        /// The instantiated source the diagnostics point into.
        source: String,
        /// What the compiler said.
        diagnostics: Vec<crate::Diagnostic>,
    },
}

/// Binds the template's parameters that `values` names (the others stay parameters) and
/// compiles the result: `header` (without `//`) is written as its first comment line. Text
/// parameters are quoted, numbers and symbols written as they are.
pub fn instantiate(
    template: &str,
    header: &str,
    values: &BTreeMap<String, String>,
    catalog: &crate::Catalog,
) -> Result<Instantiated, InstantiateError> {
    let unbound = crate::compile_source(template, catalog, &BTreeMap::new())
        .map_err(InstantiateError::Template)?;
    let is_text = |name: &str| {
        unbound
            .params
            .get(name)
            .is_some_and(|u| u.expected == "a string")
    };
    let used: BTreeMap<String, String> = values
        .iter()
        .filter(|(k, _)| unbound.params.contains_key(*k))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let body = substitute(template, &used, is_text);
    let source = format!("// {}\n{body}", header.replace('\n', " "));
    match crate::compile_source(&source, catalog, &BTreeMap::new()) {
        Ok(compiled) => Ok(Instantiated {
            source,
            bound: used.into_keys().collect(),
            compiled,
        }),
        Err(diagnostics) => Err(InstantiateError::Result {
            source,
            diagnostics,
        }),
    }
}
