//! The terrain map itself: named float layers over one [`GridGeometry`] and a class
//! per cell ([`TerrainMap`], [`Layer`], [`CellClass`]). NaN in a layer means no data.

use parallax_image::FloatImage;

use crate::GridGeometry;

/// The named float layers of a [`TerrainMap`] (in the spirit of `grid_map`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layer {
    /// Points binned into the cell (0 for none; never NaN).
    Count,
    /// Lowest point height, m.
    MinHeight,
    /// Highest point height, m.
    MaxHeight,
    /// Mean point height (the elevation), m.
    MeanHeight,
    /// Variance of the point heights in the cell, m².
    Variance,
    /// Tilt of the patch plane's normal from vertical, degrees.
    Slope,
    /// RMS residual of the patch plane fit, m.
    Roughness,
    /// Largest height difference in the patch (max of maxima − min of minima), m.
    Step,
    /// Goodness in [0, 1]: 1 very safe, 0 very unsafe.
    Goodness,
}

impl Layer {
    /// Number of layers.
    pub const COUNT: usize = 9;
    /// All layers, in storage order.
    pub const ALL: [Layer; Layer::COUNT] = [
        Layer::Count,
        Layer::MinHeight,
        Layer::MaxHeight,
        Layer::MeanHeight,
        Layer::Variance,
        Layer::Slope,
        Layer::Roughness,
        Layer::Step,
        Layer::Goodness,
    ];

    /// The layer's name (as `grid_map` would name it).
    pub fn name(self) -> &'static str {
        match self {
            Layer::Count => "count",
            Layer::MinHeight => "min",
            Layer::MaxHeight => "max",
            Layer::MeanHeight => "elevation",
            Layer::Variance => "variance",
            Layer::Slope => "slope",
            Layer::Roughness => "roughness",
            Layer::Step => "step",
            Layer::Goodness => "goodness",
        }
    }

    /// Looks a layer up by [`Layer::name`].
    pub fn from_name(name: &str) -> Option<Layer> {
        Layer::ALL.into_iter().find(|l| l.name() == name)
    }

    pub(crate) fn slot(self) -> usize {
        self as usize
    }
}

/// Traversability class of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CellClass {
    /// goodness ≥ `safe_above`.
    Safe,
    /// `unsafe_below` ≤ goodness < `safe_above`.
    SomewhatSafe,
    /// goodness < `unsafe_below`.
    Unsafe,
    /// Fewer than `min_points` points, or a patch that fixes no plane.
    Unknown,
}

impl CellClass {
    /// Classifies a goodness (NaN → unknown).
    pub fn from_goodness(goodness: f32, safe_above: f32, unsafe_below: f32) -> CellClass {
        if goodness.is_nan() {
            CellClass::Unknown
        } else if goodness >= safe_above {
            CellClass::Safe
        } else if goodness < unsafe_below {
            CellClass::Unsafe
        } else {
            CellClass::SomewhatSafe
        }
    }
}

/// Cells per class.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ClassCounts {
    pub safe: usize,
    pub somewhat_safe: usize,
    pub r#unsafe: usize,
    pub unknown: usize,
}

impl ClassCounts {
    /// Adds one cell of `class`.
    pub fn add(&mut self, class: CellClass) {
        match class {
            CellClass::Safe => self.safe += 1,
            CellClass::SomewhatSafe => self.somewhat_safe += 1,
            CellClass::Unsafe => self.r#unsafe += 1,
            CellClass::Unknown => self.unknown += 1,
        }
    }

    /// Cells with a class other than unknown.
    pub fn known(&self) -> usize {
        self.safe + self.somewhat_safe + self.r#unsafe
    }
}

/// A 2.5-D terrain map: layers in raster order (row 0 far, column 0 left; see
/// [`GridGeometry`]) and one class per cell.
#[derive(Clone, Debug)]
pub struct TerrainMap {
    pub(crate) geometry: GridGeometry,
    pub(crate) layers: Vec<Vec<f32>>,
    pub(crate) classes: Vec<CellClass>,
    pub(crate) counts: ClassCounts,
    pub(crate) points_binned: usize,
}

impl TerrainMap {
    /// An empty map (every cell unknown, every layer NaN, counts 0).
    pub fn new(geometry: GridGeometry) -> Self {
        let n = geometry.len();
        let layers = Layer::ALL
            .iter()
            .map(|l| vec![if *l == Layer::Count { 0.0 } else { f32::NAN }; n])
            .collect();
        Self {
            geometry,
            layers,
            classes: vec![CellClass::Unknown; n],
            counts: ClassCounts {
                unknown: n,
                ..ClassCounts::default()
            },
            points_binned: 0,
        }
    }

    /// The grid.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// One layer, `rows * cols` values in raster order.
    pub fn layer(&self, layer: Layer) -> &[f32] {
        &self.layers[layer.slot()]
    }

    /// A layer's value at (col, row).
    pub fn value(&self, layer: Layer, col: usize, row: usize) -> f32 {
        self.layers[layer.slot()][row * self.geometry.cols + col]
    }

    /// A layer as an image, one pixel per cell (row 0 = far edge, so forward is up).
    pub fn layer_image(&self, layer: Layer) -> FloatImage {
        let g = &self.geometry;
        FloatImage::from_fn(g.cols, g.rows, |x, y| self.value(layer, x, y))
    }

    /// Class of every cell, raster order.
    pub fn classes(&self) -> &[CellClass] {
        &self.classes
    }

    /// Class at (col, row).
    pub fn class(&self, col: usize, row: usize) -> CellClass {
        self.classes[row * self.geometry.cols + col]
    }

    /// Class of the cell holding ground point (x, y); `None` outside the map.
    pub fn class_at(&self, x_m: f32, y_m: f32) -> Option<CellClass> {
        self.geometry.index_of(x_m, y_m).map(|i| self.classes[i])
    }

    /// Cells per class.
    pub fn class_counts(&self) -> ClassCounts {
        self.counts
    }

    /// Points of the last cloud that fell inside the map.
    pub fn points_binned(&self) -> usize {
        self.points_binned
    }
}
