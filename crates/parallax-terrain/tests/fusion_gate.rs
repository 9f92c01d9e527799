//! Fusion's rules cell by cell: the gate, the window, the files and the errors.

mod common;

use common::{fused_map, patch};
use parallax_geometry::RigidTransform;
use parallax_image::read_pfm;
use parallax_terrain::*;

#[test]
fn the_gate_fuses_agreement_replaces_on_higher_and_confirms_lower() {
    let mut fused = fused_map(None);
    let id = RigidTransform::IDENTITY;
    let var = HeightVariance::Constant(1e-4);
    let cells = 64;
    let mean = |f: &mut FusedTerrainMap| f.evaluate().value(Layer::MeanHeight, 32, 60);
    assert_eq!(
        fused.integrate(&patch(0.0), var, &id).unwrap().cells_new,
        cells
    );
    // Equal variances, 1 cm apart (inside 3 σ): the mean is halfway, the variance halved.
    assert_eq!(
        fused.integrate(&patch(0.01), var, &id).unwrap().cells_fused,
        cells
    );
    assert!((mean(&mut fused) - 0.005).abs() < 1e-6);
    assert!((fused.height_variance_m2(32, 60) - 5e-5).abs() < 1e-9);
    // 0.2 m lower: rejected once (the map keeps 0.005), accepted when a second frame agrees.
    assert_eq!(
        fused
            .integrate(&patch(-0.2), var, &id)
            .unwrap()
            .cells_rejected,
        cells
    );
    assert!((mean(&mut fused) - 0.005).abs() < 1e-6);
    assert_eq!(
        fused.integrate(&patch(-0.2), var, &id).unwrap().cells_fused,
        cells
    );
    assert!(mean(&mut fused) < -0.19);
    // 0.3 m higher: an obstacle appeared, it replaces the cell at once.
    assert_eq!(
        fused
            .integrate(&patch(0.3), var, &id)
            .unwrap()
            .cells_replaced,
        cells
    );
    assert_eq!(mean(&mut fused), 0.3);
    assert_eq!(fused.totals().cells_rejected, cells);
    assert_eq!(fused.frames_integrated(), 5);
}

#[test]
fn cells_outside_the_window_are_dropped() {
    let near = RigidTransform::IDENTITY;
    let far = RigidTransform::from_translation([0.0, 7.0, 0.0]);
    let var = HeightVariance::Constant(1e-4);
    // Within 3.5 m of the first robot (the patch is 2-3 m ahead), beyond it from the
    // second, whose floor lies 0.5-1.5 m ahead of it: map y ∈ [7.5, 8.5].
    let ahead: Vec<[f32; 3]> = patch(0.0)
        .iter()
        .map(|p| [p[0], p[1] - 1.5, p[2]])
        .collect();
    for (window_m, first_kept) in [(None, true), (Some(3.5), false)] {
        let mut fused = fused_map(window_m);
        fused.integrate(&patch(0.0), var, &near).unwrap();
        let stats = fused.integrate(&ahead, var, &far).unwrap();
        assert_eq!(stats.cells_dropped, if first_kept { 0 } else { 64 });
        let map = fused.evaluate();
        assert_eq!(map.class_at(0.0, 2.5) == Some(CellClass::Safe), first_kept);
        assert_eq!(map.class_at(0.0, 8.0), Some(CellClass::Safe));
        assert!(fused.height_variance_m2(32, 60).is_nan() != first_kept);
    }
}

#[test]
fn files_are_the_single_frame_ones_plus_variance() {
    let mut fused = fused_map(None);
    let id = RigidTransform::IDENTITY;
    fused
        .integrate(&patch(0.0), HeightVariance::Constant(4e-4), &id)
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = fused
        .write_files(dir.path(), &RenderOptions::default())
        .unwrap();
    for f in [
        "map.png",
        "goodness.pfm",
        "elevation.pfm",
        "count.pfm",
        "map.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // map.json says how the map was fused
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("map.json")).unwrap())
            .unwrap();
    let fusion = &json["fusion"];
    assert_eq!(fusion["frames"], 1);
    assert_eq!(fusion["uncertainty_sigmas"], 2.0);
    assert_eq!(fusion["undecided_fraction"], 0.75);
    assert_eq!(fusion["gate_sigma"], 3.0);
    // written as the f32 reads (1e-6), not widened (9.99999997e-7)
    assert_eq!(fusion["min_variance_m2"], 1e-6);
    assert!(json["counts"].is_object());
    let var = read_pfm(&files.variance_pfm).unwrap();
    assert_eq!((var.width(), var.height()), (64, 80));
    assert_eq!(var.get(32, 60), 4e-4);
    assert_eq!(var.get(0, 0), f32::INFINITY);
}

#[test]
fn bad_options_and_mismatched_variances_are_errors() {
    for bad in [
        FusionParams {
            gate_sigma: 0.0,
            ..FusionParams::default()
        },
        FusionParams {
            min_variance_m2: f32::NAN,
            ..FusionParams::default()
        },
        FusionParams {
            window_m: Some(-1.0),
            ..FusionParams::default()
        },
    ] {
        assert!(FusedTerrainMap::new(TerrainParams::default(), bad).is_err());
    }
    let mut fused = fused_map(None);
    let e = fused
        .integrate(
            &patch(0.0),
            HeightVariance::PerPoint(&[1e-4; 3]),
            &RigidTransform::IDENTITY,
        )
        .unwrap_err();
    assert!(
        e.to_string().contains("3 height variances for 1024 points"),
        "{e}"
    );
}

#[test]
fn the_fused_map_takes_its_uncertainty_margin_from_the_fusion_options() {
    // The single frame's k and undecided fraction are not the fused map's (terrain
    // README, *Robust defaults*, round 7): the fusion options' win.
    let single = TerrainParams {
        uncertainty_sigmas: 1.25,
        undecided_fraction: 0.4,
        ..TerrainParams::default()
    };
    let fused = FusedTerrainMap::new(single.clone(), FusionParams::default()).unwrap();
    assert_eq!(
        (
            fused.params().uncertainty_sigmas,
            fused.params().undecided_fraction
        ),
        (
            DEFAULT_FUSED_UNCERTAINTY_SIGMAS,
            DEFAULT_FUSED_UNDECIDED_FRACTION
        )
    );
    let own = FusionParams {
        uncertainty_sigmas: 3.0,
        undecided_fraction: 0.5,
        ..FusionParams::default()
    };
    let fused = FusedTerrainMap::new(single.clone(), own).unwrap();
    assert_eq!(fused.params().uncertainty_sigmas, 3.0);
    assert_eq!(fused.params().undecided_fraction, 0.5);
    for (k, u) in [(-1.0, 0.5), (f32::NAN, 0.5), (2.0, 0.0)] {
        let bad = FusionParams {
            uncertainty_sigmas: k,
            undecided_fraction: u,
            ..FusionParams::default()
        };
        let e = FusedTerrainMap::new(single.clone(), bad).err();
        assert!(
            e.as_ref().is_some_and(|e| matches!(
                e,
                TerrainError::InvalidParam { name, .. }
                    if *name == "uncertainty_sigmas" || *name == "undecided_fraction"
            )),
            "{k} {u}: {e:?}"
        );
    }
}
