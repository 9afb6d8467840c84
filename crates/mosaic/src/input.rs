//! The survey as the log has it: each image with the navigation estimate at its time and
//! the camera's geometry (`/camera/image`, `/camera/navigation`), the true poses when the
//! log has them (`/camera/truth`, a simulated run), and the area the `Survey` primitive
//! was asked to cover (`/mission/records`).

use std::collections::BTreeMap;
use std::path::Path;

use base64::Engine as _;
use serde::Deserialize;

use crate::Error;

/// The navigation estimate at an image's time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nav {
    /// Position and attitude.
    pub pose: camera::Pose,
    /// Position σ (m).
    pub sigma: [f64; 3],
    /// Altitude above the seabed (m), if measured.
    pub altitude: Option<f64>,
}

impl Nav {
    /// The seabed's depth under the vehicle: the altitude is measured along the body's z.
    pub fn seabed_depth(&self) -> Option<f64> {
        let [r, p, _] = self.pose.rpy;
        self.altitude
            .map(|a| self.pose.position[2] + a * r.cos() * p.cos())
    }
}

/// The true pose at an image's time (from a simulated run's log).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// Position and attitude.
    pub pose: camera::Pose,
    /// The flat seabed's depth (m).
    pub seabed_depth: f64,
}

/// One image of the survey.
#[derive(Clone, Debug)]
pub struct Shot {
    /// Its number in the run.
    pub seq: u32,
    /// When (ns).
    pub stamp: u64,
    /// The image.
    pub image: image::GrayImage,
    /// The estimate at its time, if the vehicle had one.
    pub nav: Option<Nav>,
    /// The truth, if the log has it.
    pub truth: Option<Truth>,
}

/// What the log holds of a survey.
#[derive(Clone, Debug)]
pub struct Survey {
    /// The camera.
    pub camera: camera::Camera,
    /// The images, in order.
    pub shots: Vec<Shot>,
    /// The area `Survey(north_min, east_min, north_max, east_max, ...)` was given, if the
    /// log records the action: north `[min, max]`, east `[min, max]`.
    pub area: Option<([f64; 2], [f64; 2])>,
    /// What could not be used, and why (images with corrupt bytes, without navigation).
    pub warnings: Vec<String>,
}

#[derive(Deserialize)]
struct NavMsg {
    seq: u32,
    camera: camera::Camera,
    navigation: Option<NavFields>,
}

#[derive(Deserialize)]
struct NavFields {
    position: [f64; 3],
    rpy: [f64; 3],
    position_sigma: [f64; 3],
    altitude: Option<f64>,
    valid: bool,
}

#[derive(Deserialize)]
struct TruthMsg {
    position: [f64; 3],
    rpy: [f64; 3],
    seabed_depth: f64,
}

#[derive(Deserialize)]
struct ImageMsg {
    format: String,
    data: String,
}

/// Reads the survey out of the MCAP log at `path`.
pub fn read_log(path: &Path) -> Result<Survey, Error> {
    let bytes = std::fs::read(path)
        .map_err(|e| Error::Input(format!("cannot read {}: {e}", path.display())))?;
    read_bytes(&bytes, &path.display().to_string())
}

/// Reads the survey out of an MCAP log's bytes (`name` for messages).
pub fn read_bytes(bytes: &[u8], name: &str) -> Result<Survey, Error> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(Error::Input(format!(
            "{name} is not an MCAP file (no MCAP magic at its start)"
        )));
    }
    let stream = mcap::MessageStream::new(bytes)
        .map_err(|e| Error::Input(format!("{name} is not an MCAP file: {e}")))?;
    let mut images: BTreeMap<u64, Vec<u8>> = BTreeMap::new();
    let mut navs: BTreeMap<u64, NavMsg> = BTreeMap::new();
    let mut truths: BTreeMap<u64, TruthMsg> = BTreeMap::new();
    let mut area = None;
    let mut warnings = Vec::new();
    let mut bad_images = Vec::new();
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                warnings.push(format!("the log ends early ({e}): read up to there"));
                break;
            }
        };
        let t = m.log_time;
        match m.channel.topic.as_str() {
            "/camera/image" => {
                let decoded = serde_json::from_slice::<ImageMsg>(&m.data)
                    .ok()
                    .filter(|i| i.format == "jpeg" || i.format == "png")
                    .and_then(|i| {
                        base64::engine::general_purpose::STANDARD
                            .decode(i.data)
                            .ok()
                    });
                match decoded {
                    Some(b) => {
                        images.insert(t, b);
                    }
                    None => bad_images.push(t),
                }
            }
            "/camera/navigation" => {
                if let Ok(n) = serde_json::from_slice::<NavMsg>(&m.data) {
                    navs.insert(t, n);
                }
            }
            "/camera/truth" => {
                if let Ok(n) = serde_json::from_slice::<TruthMsg>(&m.data) {
                    truths.insert(t, n);
                }
            }
            "/mission/records" => {
                if area.is_none()
                    && let Ok(v) = serde_json::from_slice::<serde_json::Value>(&m.data)
                    && v["kind"] == "action"
                    && let Some(call) = v["call"].as_str()
                {
                    area = survey_area(call);
                }
            }
            _ => {}
        }
    }
    if images.is_empty() && bad_images.is_empty() {
        return Err(Error::Input(format!(
            "{name} has no camera images (/camera/image): was the survey run with Camera(ON)?"
        )));
    }
    if navs.is_empty() {
        return Err(Error::Input(format!(
            "{name} has images but no navigation for them (/camera/navigation)"
        )));
    }
    let camera = navs
        .values()
        .next()
        .map(|n| n.camera)
        .ok_or_else(|| Error::Input("no camera".into()))?;
    for t in bad_images {
        warnings.push(format!(
            "the image at {:.3} s is not a JPEG or PNG message: skipped",
            t as f64 * 1e-9
        ));
    }
    let mut shots = Vec::new();
    for (t, bytes) in images {
        let n = navs.get(&t);
        let seq = n.map_or(u32::MAX, |n| n.seq);
        let image = match image::load_from_memory(&bytes) {
            Ok(i) => i.to_luma8(),
            Err(e) => {
                warnings.push(format!(
                    "image {seq} at {:.3} s has corrupt bytes ({e}): skipped",
                    t as f64 * 1e-9
                ));
                continue;
            }
        };
        let k = &camera.intrinsics;
        if image.dimensions() != (k.width, k.height) {
            warnings.push(format!(
                "image {seq} is {}×{} px, the calibration says {}×{}: skipped",
                image.width(),
                image.height(),
                k.width,
                k.height
            ));
            continue;
        }
        let nav = n
            .and_then(|n| n.navigation.as_ref())
            .filter(|f| f.valid)
            .map(|f| Nav {
                pose: camera::Pose {
                    position: f.position,
                    rpy: f.rpy,
                },
                sigma: f.position_sigma,
                altitude: f.altitude,
            });
        let truth = truths.get(&t).map(|x| Truth {
            pose: camera::Pose {
                position: x.position,
                rpy: x.rpy,
            },
            seabed_depth: x.seabed_depth,
        });
        shots.push(Shot {
            seq,
            stamp: t,
            image,
            nav,
            truth,
        });
    }
    if shots.is_empty() {
        return Err(Error::Input(format!(
            "{name}: none of its images can be used: {}",
            warnings.join("; ")
        )));
    }
    Ok(Survey {
        camera,
        shots,
        area,
        warnings,
    })
}

/// The area of a `Survey(north_min, east_min, north_max, east_max, ...)` call.
fn survey_area(call: &str) -> Option<([f64; 2], [f64; 2])> {
    let args = call.strip_prefix("Survey(")?.strip_suffix(')')?;
    let v: Vec<f64> = args
        .split(',')
        .map(|a| a.trim().parse().ok())
        .collect::<Option<_>>()?;
    (v.len() >= 4).then(|| ([v[0], v[2]], [v[1], v[3]]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_survey_area_comes_from_the_call() {
        assert_eq!(
            survey_area("Survey(8, -7, 16, -1, 2.5, 0.5)"),
            Some(([8.0, 16.0], [-7.0, -1.0]))
        );
        assert_eq!(survey_area("Goto(1, 2)"), None);
        assert_eq!(survey_area("Survey(a, b)"), None);
    }

    #[test]
    fn not_a_log_is_refused_with_why() {
        let e = read_bytes(b"hello", "x.mcap").expect_err("not mcap");
        assert!(e.to_string().contains("not an MCAP file"), "{e}");
    }
}
