//! The survey's mosaic: its files, its size and georeference, a mosaic built from an uploaded
//! log, and a mosaic uploaded as PNG.

use super::*;

/// `GET /files/mosaic/PATH`: a file of the `--mosaic` directory, nothing outside it.
pub(crate) async fn mosaic_file(
    State(server): State<Shared>,
    axum::extract::Path(path): axum::extract::Path<String>,
) -> Response {
    let Some(dir) = &server.mosaic_dir() else {
        return fail(StatusCode::NOT_FOUND, "no --mosaic directory was given");
    };
    let Some(file) = confined(dir, &path) else {
        return fail(
            StatusCode::NOT_FOUND,
            format!("no file {path} in the mosaic"),
        );
    };
    match std::fs::read(&file) {
        Ok(bytes) => {
            let mime = match file.extension().and_then(|x| x.to_str()) {
                Some("png") => "image/png",
                Some("json") => "application/json",
                Some("toml") => "text/plain; charset=utf-8",
                _ => "application/octet-stream",
            };
            ([(header::CONTENT_TYPE, mime)], bytes).into_response()
        }
        Err(_) => fail(
            StatusCode::NOT_FOUND,
            format!("no file {path} in the mosaic"),
        ),
    }
}

/// The mosaic of the `--mosaic` directory, decoded once and again when `mosaic.png` changes;
/// `Err` is the answer that says why there is none.
pub(crate) fn load_mosaic(
    server: &Server,
) -> Result<(Arc<image::GrayImage>, mcl::hmi::Georef), Response> {
    let Some(dir) = &server.mosaic_dir() else {
        return Err(fail(
            StatusCode::NOT_FOUND,
            "no mosaic: start the HMI with --mosaic DIR (a rauvi-cli mosaic directory)",
        ));
    };
    let png = dir.join("mosaic.png");
    let modified = std::fs::metadata(&png)
        .and_then(|m| m.modified())
        .map_err(|e| fail(StatusCode::NOT_FOUND, format!("{}: {e}", png.display())))?;
    let mut cache = server.mosaic.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(m) = cache
        .as_ref()
        .filter(|m| m.modified == modified && m.png == png)
    {
        return Ok((m.image.clone(), m.georef.clone()));
    }
    let bad = |why: String| fail(StatusCode::UNPROCESSABLE_ENTITY, why);
    let image = image::open(&png)
        .map_err(|e| bad(format!("the mosaic {}: {e}", png.display())))?
        .to_luma8();
    let georef_path = dir.join("georef.toml");
    let text = std::fs::read_to_string(&georef_path)
        .map_err(|e| bad(format!("the mosaic's {}: {e}", georef_path.display())))?;
    let georef = mcl::hmi::Georef::from_toml(&text, &georef_path.display().to_string())
        .map_err(|e| bad(e.to_string()))?;
    let m = Mosaic {
        png,
        modified,
        image: Arc::new(image),
        georef,
    };
    let out = (m.image.clone(), m.georef.clone());
    *cache = Some(m);
    Ok(out)
}

/// `GET /api/mosaic`: the mosaic's size and georeference, and where its image is.
pub(crate) async fn mosaic_info(State(server): State<Shared>) -> Response {
    blocking("the mosaic", StatusCode::OK, move || {
        load_mosaic(&server).map(|(image, georef)| {
            json!({
                "width": image.width(),
                "height": image.height(),
                "georef": georef,
                "image": "/files/mosaic/mosaic.png",
            })
        })
    })
    .await
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BuildRequest {
    log: String,
}

/// `POST /api/mosaic/build {"log": NAME}`: the photo-mosaic of a survey's log of the logs
/// directory, as `rauvi-cli mosaic` builds it, written to `mosaic-STEM/` beside the log; it
/// becomes the mosaic the page shows. One build at a time (409).
pub(crate) async fn mosaic_build(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    let request: BuildRequest =
        match json_body(&headers, &body, "send {\"log\": \"run-1-survey.mcap\"}") {
            Ok(r) => r,
            Err(r) => return r,
        };
    blocking(
        "the mosaic",
        StatusCode::OK,
        move || -> Result<Value, Response> {
            let Ok(_one) = server.building.try_lock() else {
                return Err(fail(
                    StatusCode::CONFLICT,
                    "a mosaic is being built: wait for it",
                ));
            };
            let logs = server.logs();
            let path = confined(&logs, &request.log)
                .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                .ok_or_else(|| {
                    fail(
                        StatusCode::NOT_FOUND,
                        format!("no log {} in {}", request.log, logs.display()),
                    )
                })?;
            let unusable = |why: String| fail(StatusCode::UNPROCESSABLE_ENTITY, why);
            let survey = mosaic::read_log(&path).map_err(|e| unusable(e.to_string()))?;
            let m = mosaic::build(&survey, &mosaic::Options::default(), &mut |_, _, _| {})
                .map_err(|e| unusable(e.to_string()))?;
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let dir = logs.join(format!("mosaic-{stem}"));
            let io = |e: std::io::Error| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("{}: {e}", dir.display()),
                )
            };
            std::fs::create_dir_all(&dir).map_err(io)?;
            m.image.save(dir.join("mosaic.png")).map_err(|e| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("the mosaic's image: {e}"),
                )
            })?;
            let georef = mcl::hmi::Georef {
                origin_north: m.origin[0],
                origin_east: m.origin[1],
                metres_per_pixel: m.metres_per_pixel,
                rotation_deg: 0.0,
            };
            let toml = toml::to_string(&georef).map_err(|e| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("the georeference: {e}"),
                )
            })?;
            std::fs::write(
                dir.join("georef.toml"),
                format!(
                    "# The georeference of the mosaic of {}, built by the rauvi HMI.\n{toml}",
                    request.log
                ),
            )
            .map_err(io)?;
            let report = serde_json::to_value(&m.report).unwrap_or_default();
            std::fs::write(
                dir.join("report.json"),
                serde_json::to_string_pretty(&report).unwrap_or_default(),
            )
            .map_err(io)?;
            *server.mosaic_dir.lock().unwrap_or_else(|p| p.into_inner()) = Some(dir.clone());
            Ok(json!({
                "directory": dir.display().to_string(),
                "width": m.image.width(),
                "height": m.image.height(),
                "metres_per_pixel": m.metres_per_pixel,
                "images": m.report.images,
                "key_images": m.report.key_images.len(),
                "residual_rms_px": m.report.residual_rms_px,
                "coverage": m.report.coverage,
                "warnings": m.report.warnings,
            }))
        },
    )
    .await
}

/// The largest mosaic side an upload may have (px).
pub const MAX_MOSAIC_SIDE: u32 = 16_384;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MosaicUpload {
    /// The mosaic's PNG, base64.
    png: String,
    /// Its georeference, as `georef.toml`'s text.
    georef: String,
}

/// `POST /api/mosaic/upload {png, georef}`: a mosaic made elsewhere (its PNG in base64 and
/// its `georef.toml`), checked — the image decodes, is grey or turns grey, at most
/// [`MAX_MOSAIC_SIDE`] a side; the georeference reads and is valid — kept under the logs
/// directory and shown.
pub(crate) async fn mosaic_upload(
    State(server): State<Shared>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> Response {
    use base64::Engine as _;
    let request: MosaicUpload = match json_body(
        &headers,
        &body,
        "send {\"png\": \"BASE64\", \"georef\": \"origin_north = …\"}",
    ) {
        Ok(r) => r,
        Err(r) => return r,
    };
    blocking(
        "the upload",
        StatusCode::CREATED,
        move || -> Result<Value, Response> {
            let unusable = |why: String| fail(StatusCode::UNPROCESSABLE_ENTITY, why);
            let georef = mcl::hmi::Georef::from_toml(&request.georef, "the uploaded georeference")
                .map_err(|e| unusable(e.to_string()))?;
            let png = base64::engine::general_purpose::STANDARD
                .decode(request.png.trim())
                .map_err(|e| unusable(format!("the mosaic is not base64: {e}")))?;
            let format =
                image::guess_format(&png).map_err(|e| unusable(format!("the mosaic: {e}")))?;
            if format != image::ImageFormat::Png {
                return Err(unusable(format!("the mosaic is {format:?}, not PNG")));
            }
            let reader = image::ImageReader::with_format(
                std::io::Cursor::new(&png),
                image::ImageFormat::Png,
            );
            let (w, h) = reader
                .into_dimensions()
                .map_err(|e| unusable(format!("the mosaic: {e}")))?;
            if w == 0 || h == 0 || w > MAX_MOSAIC_SIDE || h > MAX_MOSAIC_SIDE {
                return Err(unusable(format!(
                    "the mosaic is {w} × {h} px: each side from 1 to {MAX_MOSAIC_SIDE}"
                )));
            }
            let image = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
                .map_err(|e| unusable(format!("the mosaic: {e}")))?
                .to_luma8();
            let stamp = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_millis());
            let dir = server.logs().join(format!("mosaic-upload-{stamp}"));
            let io = |e: String| {
                fail(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("{}: {e}", dir.display()),
                )
            };
            std::fs::create_dir_all(&dir).map_err(|e| io(e.to_string()))?;
            image
                .save(dir.join("mosaic.png"))
                .map_err(|e| io(e.to_string()))?;
            std::fs::write(dir.join("georef.toml"), &request.georef)
                .map_err(|e| io(e.to_string()))?;
            *server.mosaic_dir.lock().unwrap_or_else(|p| p.into_inner()) = Some(dir.clone());
            Ok(json!({
                "directory": dir.display().to_string(),
                "width": w,
                "height": h,
                "georef": georef,
            }))
        },
    )
    .await
}
