//! The files of a map: `map.png` (the top-down picture with its labels and legend),
//! `goodness.pfm`, `elevation.pfm`, `count.pfm` (one
//! pixel per cell, row 0 the far edge, column 0 the left edge) and `map.json`.

use std::path::{Path, PathBuf};

use parallax_image::{save_rgb_png, write_pfm};
use serde_json::json;

use crate::{render_map_picture, Layer, RenderOptions, TerrainError, TerrainMap, TerrainParams};

/// An f32 as the f64 with the same shortest decimal form (0.2, not 0.200000003).
pub(crate) fn tidy(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(f64::from(v))
}

/// Where [`write_map_files`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct MapFiles {
    pub png: PathBuf,
    pub goodness_pfm: PathBuf,
    pub elevation_pfm: PathBuf,
    pub count_pfm: PathBuf,
    pub json: PathBuf,
}

/// `map.json`: the geometry (`cell_m`, `cols`, `rows`, `x_min_m`, `y_min_m` = the
/// near-left corner), `min_points`, `safe_above`, `unsafe_below`, the cells per class
/// (`counts`), and the other options used.
pub fn map_json(map: &TerrainMap, params: &TerrainParams, patch_cells: usize) -> serde_json::Value {
    let g = map.geometry();
    let c = map.class_counts();
    json!({
        "cell_m": tidy(g.cell_m),
        "cols": g.cols,
        "rows": g.rows,
        "x_min_m": tidy(g.x_min_m),
        "y_min_m": tidy(g.y_min_m),
        "min_points": params.min_points,
        "safe_above": tidy(params.safe_above),
        "unsafe_below": tidy(params.unsafe_below),
        "counts": {
            "safe": c.safe,
            "somewhat_safe": c.somewhat_safe,
            "unsafe": c.r#unsafe,
            "unknown": c.unknown,
        },
        "patch_m": tidy(params.patch_m),
        "patch_cells": patch_cells,
        "max_slope_deg": tidy(params.max_slope_deg),
        "max_step_m": tidy(params.max_step_m),
        "step_from": params.step_from,
        "max_roughness_m": tidy(params.max_roughness_m),
        "max_height_m": params.max_height_m.is_finite().then(|| tidy(params.max_height_m)),
        "points_binned": map.points_binned(),
        "raster": "row 0 = far edge (y = y_min_m + rows*cell_m), column 0 = left edge (x = x_min_m); PFM inf = no data",
    })
}

/// Writes the five files into `dir` (created if missing).
pub fn write_map_files(
    dir: &Path,
    map: &TerrainMap,
    params: &TerrainParams,
    patch_cells: usize,
    render: &RenderOptions,
) -> Result<MapFiles, TerrainError> {
    write_map_files_with(dir, map, params, patch_cells, render, None)
}

/// [`write_map_files`] with one more `map.json` key (a fused map's `fusion`).
pub(crate) fn write_map_files_with(
    dir: &Path,
    map: &TerrainMap,
    params: &TerrainParams,
    patch_cells: usize,
    render: &RenderOptions,
    extra: Option<(&str, serde_json::Value)>,
) -> Result<MapFiles, TerrainError> {
    render.image_size(map.geometry())?;
    std::fs::create_dir_all(dir).map_err(|source| TerrainError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let files = MapFiles {
        png: dir.join("map.png"),
        goodness_pfm: dir.join("goodness.pfm"),
        elevation_pfm: dir.join("elevation.pfm"),
        count_pfm: dir.join("count.pfm"),
        json: dir.join("map.json"),
    };
    let picture = render_map_picture(map, render, params.safe_above, params.unsafe_below);
    save_rgb_png(&files.png, &picture)?;
    write_pfm(&files.goodness_pfm, &map.layer_image(Layer::Goodness))?;
    write_pfm(&files.elevation_pfm, &map.layer_image(Layer::MeanHeight))?;
    write_pfm(&files.count_pfm, &map.layer_image(Layer::Count))?;
    let mut json = map_json(map, params, patch_cells);
    if let (Some((key, value)), Some(object)) = (extra, json.as_object_mut()) {
        object.insert(key.to_string(), value);
    }
    let text = serde_json::to_string_pretty(&json).map_err(|source| TerrainError::Json {
        path: files.json.clone(),
        source,
    })?;
    let text = text + "\n";
    parallax_image::atomic::write_file_atomically(&files.json, text.as_bytes()).map_err(
        |source| TerrainError::Io {
            path: files.json.clone(),
            source,
        },
    )?;
    Ok(files)
}
