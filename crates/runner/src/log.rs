//! The MCAP log of a run, Foxglove-ready, written by its own thread.
//!
//! [`McapLog`] is an [`Observer`]: it turns samples and records into JSON messages (with
//! jsonschema schemas; the Foxglove ones by their well-known names) and hands them to a
//! writer thread over a channel, so nothing in the run waits for the disk. The writer
//! closes an MCAP chunk and flushes it to the file every [`FLUSH_EVERY`] of simulated time,
//! so a crash leaves a file readable up to the last flush; [`McapLog::finish`] writes the
//! summary (statistics, indexes).
//!
//! Frames: `ned` is the mission frame (north, east, down from the launch point); `map` is
//! the same origin with z up (Foxglove's 3D view expects z up), `vehicle` is the true body
//! frame, `vehicle_estimate` the navigator's, `tool` and `object` the true arm tool and
//! object.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use base64::Engine as _;
use mission::Nanos;
use serde_json::{Value, json};

use crate::{Observer, Record, RecordKind, Sample};

/// Simulated time between two flushes of the log (ns).
pub const FLUSH_EVERY: Nanos = 1_000_000_000;

/// Why the log could not be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be created or written.
    #[error("cannot write the log {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("cannot write the log {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Why.
        source: mcap::McapError,
    },
    /// The writer thread ended early (it panicked).
    #[error("the log writer of {0} stopped")]
    Writer(PathBuf),
}

/// The topics, with their schema names.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Topic {
    Tf,
    TruthPath,
    NavPath,
    Scene,
    Log,
    Records,
    Marking,
    Net,
    Primitives,
    Vehicle,
    Navigation,
    Arm,
    Object,
    Tasks,
    Report,
    Sensor(u8),
    Image,
    Calibration,
    ImageNavigation,
    ImageTruth,
}

/// The simulator's sensors, by the `sensor` tag of their readings, in `Topic::Sensor` order.
const SENSORS: [&str; 7] = ["dvl", "depth", "ahrs", "usbl", "altimeter", "arm", "safety"];

const TOPICS: [(Topic, &str, &str); 26] = [
    (Topic::Tf, "/tf", "foxglove.FrameTransform"),
    (Topic::TruthPath, "/vehicle/path", "foxglove.PosesInFrame"),
    (
        Topic::NavPath,
        "/vehicle/estimate_path",
        "foxglove.PosesInFrame",
    ),
    (Topic::Scene, "/scene", "foxglove.SceneUpdate"),
    (Topic::Log, "/mission/log", "foxglove.Log"),
    (Topic::Records, "/mission/records", "rauvi.Record"),
    (Topic::Marking, "/mission/marking", "rauvi.Marking"),
    (Topic::Net, NET_TOPIC, "rauvi.Net"),
    (Topic::Primitives, "/mission/primitives", "rauvi.Primitives"),
    (Topic::Vehicle, "/vehicle/state", "rauvi.VehicleState"),
    (Topic::Navigation, "/vehicle/navigation", "rauvi.Navigation"),
    (Topic::Arm, "/arm/state", "rauvi.ArmState"),
    (Topic::Object, "/object/state", "rauvi.ObjectState"),
    (Topic::Tasks, "/runtime/tasks", "rauvi.TaskStats"),
    (Topic::Report, "/mission/report", "rauvi.Report"),
    (Topic::Sensor(0), "/sensors/dvl", "rauvi.Dvl"),
    (Topic::Sensor(1), "/sensors/depth", "rauvi.Depth"),
    (Topic::Sensor(2), "/sensors/ahrs", "rauvi.Ahrs"),
    (Topic::Sensor(3), "/sensors/usbl", "rauvi.Usbl"),
    (Topic::Sensor(4), "/sensors/altimeter", "rauvi.Altimeter"),
    (Topic::Sensor(5), "/sensors/arm", "rauvi.ArmSensors"),
    (Topic::Sensor(6), "/sensors/safety", "rauvi.Safety"),
    (Topic::Image, IMAGE_TOPIC, "foxglove.CompressedImage"),
    (
        Topic::Calibration,
        "/camera/calibration",
        "foxglove.CameraCalibration",
    ),
    (
        Topic::ImageNavigation,
        IMAGE_NAVIGATION_TOPIC,
        "rauvi.ImageNavigation",
    ),
    (Topic::ImageTruth, IMAGE_TRUTH_TOPIC, "rauvi.ImageTruth"),
];

/// The mission's net, once at the start (`rauvi.Net`: `dot`, the Graphviz export whose
/// places are `p{index}` as `/mission/marking`'s `ids` name them, and the net's size).
pub const NET_TOPIC: &str = "/mission/net";
/// The camera's images (`foxglove.CompressedImage`, JPEG).
pub const IMAGE_TOPIC: &str = "/camera/image";
/// Each image's navigation estimate and the camera's geometry (`rauvi.ImageNavigation`).
pub const IMAGE_NAVIGATION_TOPIC: &str = "/camera/navigation";
/// Each image's true pose (`rauvi.ImageTruth`), for observers and tests.
pub const IMAGE_TRUTH_TOPIC: &str = "/camera/truth";
/// JPEG quality of the logged images.
pub const JPEG_QUALITY: u8 = 92;

enum Msg {
    Data {
        topic: Topic,
        t: Nanos,
        data: Vec<u8>,
    },
    /// An image to encode (in the writer's thread) and log.
    Image {
        t: Nanos,
        width: u32,
        height: u32,
        pixels: Vec<u8>,
    },
    Flush,
}

/// The log of one run.
pub struct McapLog {
    path: PathBuf,
    tx: Option<SyncSender<Msg>>,
    thread: Option<JoinHandle<Result<mcap::records::Statistics, LogError>>>,
    next_flush: Nanos,
    path_truth: Vec<Value>,
    path_nav: Vec<Value>,
    next_path: Nanos,
    next_scene: Nanos,
    /// Hull half extents (m) and object size (m), for the scene.
    hull: [f64; 3],
    object: Option<[f64; 3]>,
    recovery: [f64; 2],
    seabed: f64,
}

/// Poses kept in the published paths (1 Hz: the last 20 minutes).
const PATH_POSES: usize = 1200;

fn time(t: Nanos) -> Value {
    json!({ "sec": t / 1_000_000_000, "nsec": t % 1_000_000_000 })
}

fn v3(p: [f64; 3]) -> Value {
    json!({ "x": p[0], "y": p[1], "z": p[2] })
}

/// A quaternion given as (w, x, y, z).
fn quat(q: [f64; 4]) -> Value {
    json!({ "x": q[1], "y": q[2], "z": q[3], "w": q[0] })
}

/// (w, x, y, z) of roll, pitch, yaw (ZYX).
fn rpy_quat(rpy: [f64; 3]) -> [f64; 4] {
    let (sr, cr) = (rpy[0] / 2.0).sin_cos();
    let (sp, cp) = (rpy[1] / 2.0).sin_cos();
    let (sy, cy) = (rpy[2] / 2.0).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

fn transform(t: Nanos, parent: &str, child: &str, p: [f64; 3], q: [f64; 4]) -> Value {
    json!({
        "timestamp": time(t),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": v3(p),
        "rotation": quat(q),
    })
}

fn pose(p: [f64; 3], q: [f64; 4]) -> Value {
    json!({ "position": v3(p), "orientation": quat(q) })
}

impl McapLog {
    /// Creates the log at `path` for a world with this hull (half extents, m), object (size,
    /// m), recovery point and seabed depth.
    pub fn create(
        path: &Path,
        hull: [f64; 3],
        object: Option<[f64; 3]>,
        recovery: [f64; 2],
        seabed: f64,
    ) -> Result<Self, LogError> {
        let io = |source| LogError::Io {
            path: path.to_owned(),
            source,
        };
        let mc = |source| LogError::Mcap {
            path: path.to_owned(),
            source,
        };
        let file = File::create(path).map_err(io)?;
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("rauvi ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(mc)?;
        let mut ids = BTreeMap::new();
        for (topic, name, schema) in TOPICS {
            let text = schema_of(schema).to_string();
            let sid = w
                .add_schema(schema, "jsonschema", text.as_bytes())
                .map_err(mc)?;
            let cid = w
                .add_channel(sid, name, "json", &BTreeMap::new())
                .map_err(mc)?;
            ids.insert(topic, cid);
        }
        // Deep enough for a burst of records; a full queue makes the run wait, never drops.
        let (tx, rx) = sync_channel(65_536);
        let owned = path.to_owned();
        let thread = std::thread::Builder::new()
            .name("rauvi-log".into())
            .spawn(move || write_loop(w, &ids, &rx, &owned))
            .map_err(io)?;
        Ok(Self {
            path: path.to_owned(),
            tx: Some(tx),
            thread: Some(thread),
            next_flush: FLUSH_EVERY,
            path_truth: Vec::new(),
            path_nav: Vec::new(),
            next_path: 0,
            next_scene: 0,
            hull,
            object,
            recovery,
            seabed,
        })
    }

    /// Creates the log at `path` for a run without a simulated world
    /// ([`crate::own::run_architectures`]): the mission's topics (records, lines, marking,
    /// net, report) only, as no sample comes.
    pub fn without_world(path: &Path) -> Result<Self, LogError> {
        Self::create(path, [0.0; 3], None, [0.0; 2], 0.0)
    }

    fn send(&mut self, topic: Topic, t: Nanos, v: &Value) {
        if let Some(tx) = &self.tx {
            let data = v.to_string().into_bytes();
            // A writer that stopped reports at finish; until then messages go nowhere.
            if tx.send(Msg::Data { topic, t, data }).is_err() {
                self.tx = None;
            }
        }
    }

    fn scene(&mut self, t: Nanos) {
        // map (z up) → ned: x_map = east, y_map = north, z_map = up; with every scene, so a
        // player that starts mid-log has it.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        self.send(
            Topic::Tf,
            t,
            &transform(t, "map", "ned", [0.0; 3], [0.0, h, h, 0.0]),
        );
        let cube = |id: &str, frame: &str, size: [f64; 3], color: [f64; 4], at: [f64; 3]| {
            json!({
                "timestamp": time(t),
                "frame_id": frame,
                "id": id,
                "lifetime": { "sec": 0, "nsec": 0 },
                "frame_locked": true,
                "metadata": [],
                "arrows": [], "spheres": [], "cylinders": [], "lines": [],
                "triangles": [], "texts": [], "models": [],
                "cubes": [{
                    "pose": pose(at, [1.0, 0.0, 0.0, 0.0]),
                    "size": v3(size),
                    "color": { "r": color[0], "g": color[1], "b": color[2], "a": color[3] },
                }],
            })
        };
        let h = self.hull;
        let mut entities = vec![
            cube(
                "vehicle",
                "vehicle",
                [2.0 * h[0], 2.0 * h[1], 2.0 * h[2]],
                [1.0, 0.8, 0.1, 0.8],
                [0.0; 3],
            ),
            cube(
                "seabed",
                "ned",
                [200.0, 200.0, 0.02],
                [0.55, 0.45, 0.3, 0.6],
                [0.0, 0.0, self.seabed + 0.01],
            ),
            cube(
                "recovery",
                "ned",
                [0.5, 0.5, 0.05],
                [0.1, 0.9, 0.2, 0.9],
                [self.recovery[0], self.recovery[1], 0.0],
            ),
        ];
        if let Some(size) = self.object {
            entities.push(cube(
                "object",
                "object",
                size,
                [0.9, 0.2, 0.1, 1.0],
                [0.0; 3],
            ));
        }
        self.send(
            Topic::Scene,
            t,
            &json!({ "deletions": [], "entities": entities }),
        );
    }

    /// Writes the end report and the tasks' statistics, then the summary; returns the
    /// statistics the MCAP writer counted.
    pub fn finish<W: serde::Serialize>(
        mut self,
        report: &crate::Report<W>,
    ) -> Result<mcap::records::Statistics, LogError> {
        let end = report.end_ns;
        for t in &report.tasks {
            let v = serde_json::to_value(t).unwrap_or(Value::Null);
            self.send(Topic::Tasks, end, &v);
        }
        let v = serde_json::to_value(report).unwrap_or(Value::Null);
        self.send(Topic::Report, end, &v);
        self.close()
    }

    fn close(&mut self) -> Result<mcap::records::Statistics, LogError> {
        drop(self.tx.take());
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            _ => Err(LogError::Writer(self.path.clone())),
        }
    }
}

impl Drop for McapLog {
    fn drop(&mut self) {
        // Dropped without `finish` (an error in the run): still close the file properly.
        let _ = self.close();
    }
}

fn write_loop(
    mut w: mcap::Writer<BufWriter<File>>,
    ids: &BTreeMap<Topic, u16>,
    rx: &Receiver<Msg>,
    path: &Path,
) -> Result<mcap::records::Statistics, LogError> {
    let mc = |source| LogError::Mcap {
        path: path.to_owned(),
        source,
    };
    let mut seq: BTreeMap<u16, u32> = BTreeMap::new();
    let mut write = |w: &mut mcap::Writer<BufWriter<File>>,
                     topic: Topic,
                     t: Nanos,
                     data: &[u8]|
     -> Result<(), LogError> {
        let channel_id = ids[&topic];
        let s = seq.entry(channel_id).or_insert(0);
        *s += 1;
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence: *s,
                log_time: t,
                publish_time: t,
            },
            data,
        )
        .map_err(mc)
    };
    for msg in rx {
        match msg {
            Msg::Data { topic, t, data } => write(&mut w, topic, t, &data)?,
            Msg::Image {
                t,
                width,
                height,
                pixels,
            } => {
                let Some(img) = image::GrayImage::from_raw(width, height, pixels) else {
                    continue;
                };
                let mut jpeg = Vec::new();
                let encoded =
                    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, JPEG_QUALITY)
                        .encode_image(&img);
                if encoded.is_err() {
                    continue;
                }
                let v = json!({
                    "timestamp": time(t),
                    "frame_id": "camera",
                    "format": "jpeg",
                    "data": base64::engine::general_purpose::STANDARD.encode(&jpeg),
                });
                write(&mut w, Topic::Image, t, v.to_string().as_bytes())?;
            }
            Msg::Flush => w.flush().map_err(mc)?,
        }
    }
    let summary = w.finish().map_err(mc)?;
    Ok(summary.stats.unwrap_or_default())
}

impl Observer for McapLog {
    fn mission(&mut self, net: &petri::CertifiedNet, t: Nanos) {
        let n = net.net();
        self.send(
            Topic::Net,
            t,
            &json!({
                "timestamp": time(t),
                "places": n.places().len(),
                "transitions": n.transitions().len(),
                "dot": petri::export::to_dot(n),
            }),
        );
    }

    fn sample(&mut self, s: &Sample) {
        let t = s.t;
        let q = s.truth.quaternion;
        self.send(
            Topic::Tf,
            t,
            &transform(t, "ned", "vehicle", s.truth.position, q),
        );
        if let Some(n) = &s.nav {
            self.send(
                Topic::Tf,
                t,
                &transform(t, "ned", "vehicle_estimate", n.position, rpy_quat(n.rpy)),
            );
        }
        if let Some((p, q)) = s.tool {
            self.send(Topic::Tf, t, &transform(t, "ned", "tool", p, q));
        }
        if let Some(o) = &s.object {
            self.send(
                Topic::Tf,
                t,
                &transform(t, "ned", "object", o.position, o.quaternion),
            );
        }
        let error = s.nav.as_ref().map(|n| {
            n.position
                .iter()
                .zip(&s.truth.position)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        });
        self.send(
            Topic::Vehicle,
            t,
            &json!({
                "timestamp": time(t),
                "position": s.truth.position,
                "rpy": s.truth.rpy,
                "body_velocity": s.truth.body_velocity,
                "world_velocity": s.truth.world_velocity,
                "battery": s.battery,
                "lights": s.lights,
                "thrusters": s.thrusters,
            }),
        );
        if let Some(n) = &s.nav {
            self.send(
                Topic::Navigation,
                t,
                &json!({
                    "timestamp": time(t),
                    "position": n.position,
                    "velocity": n.velocity,
                    "rpy": n.rpy,
                    "position_sigma": n.position_sigma,
                    "altitude": if n.altitude.is_finite() { Value::from(n.altitude) } else { Value::Null },
                    "usbl": n.usbl == 1,
                    "valid": n.valid == 1,
                    "error": error,
                    "truth": s.truth.position,
                }),
            );
        }
        self.send(
            Topic::Arm,
            t,
            &json!({
                "timestamp": time(t),
                "joints": s.joints,
                "opening": s.opening,
            }),
        );
        if let Some(o) = &s.object {
            self.send(
                Topic::Object,
                t,
                &json!({
                    "timestamp": time(t),
                    "position": o.position,
                    "held": o.held,
                }),
            );
        }
        self.send(
            Topic::Primitives,
            t,
            &json!({ "timestamp": time(t), "active": s.active }),
        );
        if t >= self.next_path {
            self.path_truth
                .push(pose(s.truth.position, s.truth.quaternion));
            if let Some(n) = &s.nav {
                self.path_nav.push(pose(n.position, rpy_quat(n.rpy)));
            }
            for p in [&mut self.path_truth, &mut self.path_nav] {
                if p.len() > PATH_POSES {
                    p.drain(..p.len() - PATH_POSES);
                }
            }
            let truth =
                json!({ "timestamp": time(t), "frame_id": "ned", "poses": self.path_truth });
            let nav = json!({ "timestamp": time(t), "frame_id": "ned", "poses": self.path_nav });
            self.send(Topic::TruthPath, t, &truth);
            self.send(Topic::NavPath, t, &nav);
            self.next_path = t + 1_000_000_000;
        }
        if t >= self.next_scene {
            self.scene(t);
            self.next_scene = t + 10_000_000_000;
        }
        if t >= self.next_flush {
            if let Some(tx) = &self.tx
                && tx.send(Msg::Flush).is_err()
            {
                self.tx = None;
            }
            self.next_flush = t + FLUSH_EVERY;
        }
    }

    fn wants_readings(&self) -> bool {
        true
    }

    fn reading(&mut self, r: &sim::Reading) {
        let Ok(v) = serde_json::to_value(r) else {
            return;
        };
        let Some(k) = SENSORS.iter().position(|s| v["sensor"] == *s) else {
            return;
        };
        // A USBL fix is logged when it arrives (its `stamp` says when it was true).
        let t = v
            .get("arrival")
            .or_else(|| v.get("stamp"))
            .and_then(Value::as_u64)
            .unwrap_or(0);
        self.send(Topic::Sensor(k as u8), t, &v);
    }

    fn image(&mut self, i: &crate::ImageSample) {
        let f = &i.frame;
        let t = f.stamp;
        let k = &i.camera.intrinsics;
        // The camera frame (x right = starboard, y down = aft, z the optical axis) is the
        // body frame turned 90° about z, at the mount.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        self.send(
            Topic::Tf,
            t,
            &transform(t, "vehicle", "camera", i.camera.mount, [h, 0.0, 0.0, h]),
        );
        let km = k.k_matrix();
        self.send(
            Topic::Calibration,
            t,
            &json!({
                "timestamp": time(t),
                "frame_id": "camera",
                "width": k.width,
                "height": k.height,
                "distortion_model": "plumb_bob",
                "D": [k.k[0], k.k[1], 0.0, 0.0, 0.0],
                "K": km,
                "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                "P": [km[0], km[1], km[2], 0.0, km[3], km[4], km[5], 0.0, km[6], km[7], km[8], 0.0],
            }),
        );
        if let Some(tx) = &self.tx
            && tx
                .send(Msg::Image {
                    t,
                    width: f.width,
                    height: f.height,
                    pixels: f.pixels.clone(),
                })
                .is_err()
        {
            self.tx = None;
        }
        self.send(
            Topic::ImageNavigation,
            t,
            &json!({
                "timestamp": time(t),
                "stamp": t,
                "seq": f.seq,
                "camera": i.camera,
                "navigation": i.nav.map(|n| json!({
                    "position": n.position,
                    "rpy": n.rpy,
                    "position_sigma": n.position_sigma,
                    "altitude": if n.altitude.is_finite() { json!(n.altitude) } else { Value::Null },
                    "usbl": n.usbl == 1,
                    "valid": n.valid == 1,
                })),
            }),
        );
        self.send(
            Topic::ImageTruth,
            t,
            &json!({
                "timestamp": time(t),
                "stamp": t,
                "seq": f.seq,
                "position": f.truth.position,
                "rpy": f.truth.rpy,
                "lights": f.lights,
                "seabed_depth": self.seabed,
            }),
        );
    }

    fn record(&mut self, r: &Record) {
        let t = r.t;
        if let RecordKind::Marking { places, ids } = &r.kind {
            self.send(
                Topic::Marking,
                t,
                &json!({ "timestamp": time(t), "places": places, "ids": ids }),
            );
            return;
        }
        let v = serde_json::to_value(r).unwrap_or(Value::Null);
        self.send(Topic::Records, t, &v);
        if let Some(line) = r.line() {
            // foxglove.Log levels: 2 info, 3 warning, 4 error.
            let level = match &r.kind {
                RecordKind::Event { event, .. } if event == mission::TaskOutcome::Fail.event() => 3,
                RecordKind::Fault { .. } => 4,
                RecordKind::End { outcome } if *outcome != crate::RunOutcome::Ok => 4,
                _ => 2,
            };
            self.send(
                Topic::Log,
                t,
                &json!({
                    "timestamp": time(t),
                    "level": level,
                    "message": line,
                    "name": "mission",
                    "file": "",
                    "line": 0,
                }),
            );
        }
    }
}

/// The jsonschema of a message.
fn schema_of(name: &str) -> Value {
    let num = json!({ "type": "number" });
    let time_s = json!({
        "type": "object",
        "properties": { "sec": { "type": "integer", "minimum": 0 }, "nsec": { "type": "integer", "minimum": 0 } },
    });
    let vec3 = json!({
        "type": "object",
        "properties": { "x": num, "y": num, "z": num },
    });
    let quat_s = json!({
        "type": "object",
        "properties": { "x": num, "y": num, "z": num, "w": num },
    });
    let pose_s = json!({
        "type": "object",
        "properties": { "position": vec3, "orientation": quat_s },
    });
    let color = json!({
        "type": "object",
        "properties": { "r": num, "g": num, "b": num, "a": num },
    });
    let arr = |items: &Value| json!({ "type": "array", "items": items });
    let obj = |title: &str, props: Value| json!({ "title": title, "type": "object", "properties": props });
    match name {
        "foxglove.FrameTransform" => obj(
            name,
            json!({
                "timestamp": time_s,
                "parent_frame_id": { "type": "string" },
                "child_frame_id": { "type": "string" },
                "translation": vec3,
                "rotation": quat_s,
            }),
        ),
        "foxglove.PosesInFrame" => obj(
            name,
            json!({
                "timestamp": time_s,
                "frame_id": { "type": "string" },
                "poses": arr(&pose_s),
            }),
        ),
        "foxglove.SceneUpdate" => {
            let cube = json!({
                "type": "object",
                "properties": { "pose": pose_s, "size": vec3, "color": color },
            });
            let any = json!({ "type": "array" });
            let entity = json!({
                "type": "object",
                "properties": {
                    "timestamp": time_s,
                    "frame_id": { "type": "string" },
                    "id": { "type": "string" },
                    "lifetime": time_s,
                    "frame_locked": { "type": "boolean" },
                    "metadata": any, "arrows": any, "spheres": any, "cylinders": any,
                    "lines": any, "triangles": any, "texts": any, "models": any,
                    "cubes": arr(&cube),
                },
            });
            obj(name, json!({ "deletions": any, "entities": arr(&entity) }))
        }
        "foxglove.CompressedImage" => obj(
            name,
            json!({
                "timestamp": time_s,
                "frame_id": { "type": "string" },
                "data": { "type": "string", "contentEncoding": "base64" },
                "format": { "type": "string" },
            }),
        ),
        "foxglove.CameraCalibration" => {
            let nums = arr(&num);
            obj(
                name,
                json!({
                    "timestamp": time_s,
                    "frame_id": { "type": "string" },
                    "width": { "type": "integer", "minimum": 0 },
                    "height": { "type": "integer", "minimum": 0 },
                    "distortion_model": { "type": "string" },
                    "D": nums, "K": nums, "R": nums, "P": nums,
                }),
            )
        }
        "foxglove.Log" => obj(
            name,
            json!({
                "timestamp": time_s,
                "level": { "type": "integer", "enum": [0, 1, 2, 3, 4, 5] },
                "message": { "type": "string" },
                "name": { "type": "string" },
                "file": { "type": "string" },
                "line": { "type": "integer", "minimum": 0 },
            }),
        ),
        // rauvi's own messages: objects whose fields docs/run.md lists.
        _ => json!({ "title": name, "type": "object" }),
    }
}
