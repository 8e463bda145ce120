#![forbid(unsafe_code)]
//! Density grids from the files renderers read, and the scene of a ray through one.
//!
//! Mitsuba's `.vol` (0.6, 2 and 3 read the same bytes): `VOL`, the version byte 3, an int32
//! encoding (1 = float32), int32 `xres, yres, zres, channels`, six float32 of the bounding box
//! (min xyz, max xyz), then the float32 values, x fastest: `((z·yres + y)·xres + x)·channels + c`.
//! Everything is little-endian.

use std::io::Read;
use std::path::{Path, PathBuf};

use glam::DVec3;
use thiserror::Error;

use crate::media::grid::{DensityGrid, GridError, MajorantGrid, Ray};
use crate::media::majorant::MajorantSpec;
use crate::media::medium::{AlbedoSpec, ComponentSpec};
use crate::services::scene::{Scene, SceneFile};

/// The shipped procedural cloud (`assets/volumes/cloud.vol`, written by `tools/make-cloud.py`):
/// 64³ voxels of fBm under a soft falloff over `[-1, 1]³`, densities up to 6.
pub const SHIPPED_CLOUD: &[u8] = include_bytes!("../../../../assets/volumes/cloud.vol");

/// The shipped cloud's preset ray: corner to corner, `L = 2√3`.
pub const SHIPPED_RAY: &str = "-1,-1,-1:1,1,1";

/// The shipped cloud as a grid.
pub fn shipped_cloud() -> Result<DensityGrid, VolumeError> {
    parse_vol(SHIPPED_CLOUD, u64::MAX)
}

/// The scene along the shipped cloud's preset ray, under pbrt's 16³ majorant grid, on the
/// settings of `base`.
pub fn shipped_cloud_scene(base: &SceneFile) -> Result<SceneFile, VolumeError> {
    let grid = shipped_cloud()?;
    let ray = Ray::parse(SHIPPED_RAY)?;
    let mut file = scene_of_ray(&grid, &ray, 1.0, VolumeMajorant::Grid(16), base)?.file;
    file.name = SHIPPED_CLOUD_NAME.to_owned();
    Ok(file)
}

/// The shipped cloud's scene's name.
pub const SHIPPED_CLOUD_NAME: &str = "the ray through the example cloud (cloud.vol, 64³)";

/// The bytes of a `.vol` header.
pub const VOL_HEADER_BYTES: usize = 48;

/// The memory a grid may take unless the user allows more: 4 GiB of values.
pub const DEFAULT_MAX_GRID_BYTES: u64 = 4 << 30;

/// What is wrong with a volume file's bytes.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VolumeError {
    /// The file does not start with `VOL`.
    #[error("not a Mitsuba .vol file: it starts with {found:?}, not the bytes `VOL`")]
    Magic {
        /// Its first bytes.
        found: Vec<u8>,
    },
    /// A version other than 3.
    #[error("version {0} of the .vol format; only version 3 is known")]
    Version(u8),
    /// An encoding other than float32.
    #[error(
        "encoding {0} ({name}); only encoding 1 (float32) is read",
        name = encoding_name(*.0)
    )]
    Encoding(i32),
    /// A negative size in the header.
    #[error("the header gives {field} = {value}, which is negative")]
    NegativeSize {
        /// Which one.
        field: &'static str,
        /// Its value.
        value: i32,
    },
    /// The file ends before its values do.
    #[error("truncated: the header promises {expected} bytes of values, the file holds {found}")]
    Truncated {
        /// Bytes the header needs.
        expected: u64,
        /// Bytes found after the header.
        found: u64,
    },
    /// More bytes after the values than the header accounts for.
    #[error("{extra} bytes after the {expected} bytes of values that the header gives")]
    Trailing {
        /// Bytes of values.
        expected: u64,
        /// Bytes after them.
        extra: u64,
    },
    /// The grid would take more memory than allowed.
    #[error(
        "the grid needs {needed} bytes, more than the {allowed} allowed (raise it with \
         --max-grid-mb)"
    )]
    TooLarge {
        /// Bytes the values need.
        needed: u64,
        /// Bytes allowed.
        allowed: u64,
    },
    /// The sizes, the box or a value.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// Reading failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

fn encoding_name(encoding: i32) -> &'static str {
    match encoding {
        1 => "float32",
        2 => "float16",
        3 => "uint8",
        4 => "quantized directions",
        _ => "unknown",
    }
}

/// A volume file that could not be read: the file and what is wrong.
#[derive(Debug, Error)]
#[error("{path}: {reason}")]
pub struct VolumeLoadError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub reason: VolumeError,
}

/// The sizes a `.vol` header gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolHeader {
    /// Voxels per axis.
    pub resolution: [usize; 3],
    /// Values per voxel.
    pub channels: usize,
    /// The box's least corner.
    pub min: DVec3,
    /// The box's greatest corner.
    pub max: DVec3,
}

impl VolHeader {
    /// Reads and checks the 48 header bytes.
    pub fn parse(bytes: &[u8]) -> Result<Self, VolumeError> {
        if bytes.len() < VOL_HEADER_BYTES {
            if !bytes.starts_with(&b"VOL"[..bytes.len().min(3)]) {
                return Err(VolumeError::Magic {
                    found: bytes[..bytes.len().min(3)].to_vec(),
                });
            }
            return Err(VolumeError::Truncated {
                expected: VOL_HEADER_BYTES as u64,
                found: bytes.len() as u64,
            });
        }
        if &bytes[..3] != b"VOL" {
            return Err(VolumeError::Magic {
                found: bytes[..3].to_vec(),
            });
        }
        if bytes[3] != 3 {
            return Err(VolumeError::Version(bytes[3]));
        }
        let int = |at: usize| {
            i32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
        };
        let float = |at: usize| {
            f64::from(f32::from_le_bytes([
                bytes[at],
                bytes[at + 1],
                bytes[at + 2],
                bytes[at + 3],
            ]))
        };
        let encoding = int(4);
        if encoding != 1 {
            return Err(VolumeError::Encoding(encoding));
        }
        let size = |field: &'static str, at: usize| {
            let value = int(at);
            usize::try_from(value).map_err(|_| VolumeError::NegativeSize { field, value })
        };
        let resolution = [size("xres", 8)?, size("yres", 12)?, size("zres", 16)?];
        let channels = size("channels", 20)?;
        Ok(Self {
            resolution,
            channels,
            min: DVec3::new(float(24), float(28), float(32)),
            max: DVec3::new(float(36), float(40), float(44)),
        })
    }

    /// The bytes of values that follow, checked against overflow and `max_bytes`.
    pub fn data_bytes(&self, max_bytes: u64) -> Result<u64, VolumeError> {
        let values = DensityGrid::value_count(self.resolution, self.channels)?;
        let needed = (values as u64).saturating_mul(4);
        if needed > max_bytes {
            return Err(VolumeError::TooLarge {
                needed,
                allowed: max_bytes,
            });
        }
        Ok(needed)
    }
}

/// A grid from the bytes of a `.vol` file, taking at most `max_bytes` for its values.
pub fn parse_vol(bytes: &[u8], max_bytes: u64) -> Result<DensityGrid, VolumeError> {
    let header = VolHeader::parse(bytes)?;
    let needed = header.data_bytes(max_bytes)?;
    let found = (bytes.len() - VOL_HEADER_BYTES) as u64;
    check_length(needed, found)?;
    grid_of(&header, &bytes[VOL_HEADER_BYTES..])
}

fn check_length(expected: u64, found: u64) -> Result<(), VolumeError> {
    if found < expected {
        return Err(VolumeError::Truncated { expected, found });
    }
    if found > expected {
        return Err(VolumeError::Trailing {
            expected,
            extra: found - expected,
        });
    }
    Ok(())
}

fn grid_of(header: &VolHeader, values: &[u8]) -> Result<DensityGrid, VolumeError> {
    let data: Vec<f32> = values
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    Ok(DensityGrid::new(
        header.resolution,
        header.channels,
        header.min,
        header.max,
        data,
    )?)
}

/// Reads a `.vol` file: its header first, so that a size the memory cannot hold is refused
/// before anything is allocated.
pub fn load_vol(path: &Path, max_bytes: u64) -> Result<DensityGrid, VolumeLoadError> {
    let named = |reason: VolumeError| VolumeLoadError {
        path: path.to_owned(),
        reason,
    };
    let mut file = std::fs::File::open(path).map_err(|error| named(error.into()))?;
    let file_bytes = file.metadata().map_err(|error| named(error.into()))?.len();
    let mut head = Vec::with_capacity(VOL_HEADER_BYTES);
    (&mut file)
        .take(VOL_HEADER_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|error| named(error.into()))?;
    let header = VolHeader::parse(&head).map_err(named)?;
    let needed = header.data_bytes(max_bytes).map_err(named)?;
    check_length(needed, file_bytes.saturating_sub(VOL_HEADER_BYTES as u64)).map_err(named)?;
    let mut values = Vec::new();
    values.try_reserve_exact(needed as usize).map_err(|_| {
        named(VolumeError::TooLarge {
            needed,
            allowed: max_bytes,
        })
    })?;
    file.take(needed)
        .read_to_end(&mut values)
        .map_err(|error| named(error.into()))?;
    check_length(needed, values.len() as u64).map_err(named)?;
    grid_of(&header, &values).map_err(named)
}

/// The bytes of `grid` as a `.vol` file (version 3, float32).
pub fn vol_bytes(grid: &DensityGrid) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(VOL_HEADER_BYTES + 4 * grid.data().len());
    bytes.extend_from_slice(b"VOL");
    bytes.push(3);
    let [nx, ny, nz] = grid.resolution();
    for value in [1, nx, ny, nz, grid.channels()] {
        let value = i32::try_from(value).unwrap_or(i32::MAX);
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    for value in grid
        .min()
        .to_array()
        .into_iter()
        .chain(grid.max().to_array())
    {
        bytes.extend_from_slice(&(value as f32).to_le_bytes());
    }
    for value in grid.data() {
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    bytes
}

/// OpenVDB's magic number, the first four bytes of every `.vdb` file (`0x56444220`, "VDB ").
pub const VDB_MAGIC: [u8; 4] = [0x20, 0x42, 0x44, 0x56];

/// What is wrong with an OpenVDB file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum VdbError {
    /// The file does not start with OpenVDB's magic number.
    #[error("not an OpenVDB file: it starts with {found:?}, not OpenVDB's magic number")]
    Magic {
        /// Its first bytes.
        found: Vec<u8>,
    },
    /// No grid of that name.
    #[error("no grid named `{name}`; the file has {available} (pick one with --grid NAME)")]
    NoGrid {
        /// The name asked for.
        name: String,
        /// The grids it has, listed.
        available: String,
    },
    /// A grid of values other than floats.
    #[error("the grid `{name}` is a {grid_type}; only float grids (Tree_float_5_4_3) are read")]
    NotFloat {
        /// The grid.
        name: String,
        /// Its type.
        grid_type: String,
    },
    /// The reader (vdb-rs) refused the file.
    #[error("the OpenVDB reader could not read it: {0}")]
    Reader(String),
    /// The grid's dense box, padded by a voxel, is too large, or its values are not densities.
    #[error(transparent)]
    Volume(#[from] VolumeError),
}

/// Reads float grid `grid_name` (default `density`) of an OpenVDB file into a dense grid over
/// its active voxels' box, padded by one voxel of background (0) on every side, so that the
/// clamped trilinear lookup of [`DensityGrid`] is OpenVDB's background-0 lookup everywhere.
/// Voxel `(i, j, k)`'s centre is at `transform(i, j, k)`, as in OpenVDB; scale-and-translate
/// maps only (what vdb-rs reads). The reader's own panics on files it does not support are
/// caught and said as errors (its panic message is kept out of the terminal while it reads).
///
/// vdb-rs allocates what a damaged block's header says before it reads the block, which can abort
/// the process, and decodes Blosc blocks in C: read untrusted files in a process of their own
/// (`nullscope vdb-to-vol`, which the command line and the app run).
#[cfg(feature = "vdb")]
pub fn load_vdb(
    path: &Path,
    grid_name: Option<&str>,
    max_bytes: u64,
) -> Result<DensityGrid, VdbLoadError> {
    let named = |reason: VdbError| VdbLoadError {
        path: path.to_owned(),
        reason,
    };
    let mut head = [0u8; 4];
    let mut file = std::fs::File::open(path)
        .map_err(|error| named(VdbError::Volume(VolumeError::Io(error))))?;
    let read = file
        .read(&mut head)
        .map_err(|error| named(VolumeError::Io(error).into()))?;
    if read < 4 || head != VDB_MAGIC {
        return Err(named(VdbError::Magic {
            found: head[..read].to_vec(),
        }));
    }
    let reader = std::io::BufReader::new(
        std::fs::File::open(path).map_err(|error| named(VolumeError::Io(error).into()))?,
    );
    let name = grid_name.unwrap_or("density").to_owned();
    let previous_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        read_vdb_grid(reader, &name, max_bytes)
    }));
    std::panic::set_hook(previous_hook);
    match outcome {
        Ok(result) => result.map_err(named),
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|text| (*text).to_owned()))
                .unwrap_or_else(|| "it stopped on something it does not support".to_owned());
            Err(named(VdbError::Reader(
                message.lines().next().unwrap_or("").to_owned(),
            )))
        }
    }
}

#[cfg(feature = "vdb")]
fn read_vdb_grid(
    reader: std::io::BufReader<std::fs::File>,
    name: &str,
    max_bytes: u64,
) -> Result<DensityGrid, VdbError> {
    let reader_error = |error: vdb_rs::ParseError| VdbError::Reader(error.to_string());
    let mut vdb = vdb_rs::VdbReader::new(reader).map_err(reader_error)?;
    let Some(descriptor) = vdb.grid_descriptors.get(name).cloned() else {
        let mut available = vdb.available_grids();
        available.sort();
        return Err(VdbError::NoGrid {
            name: name.to_owned(),
            available: if available.is_empty() {
                "no grids".to_owned()
            } else {
                available
                    .iter()
                    .map(|name| format!("`{name}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        });
    };
    if !descriptor.grid_type.starts_with("Tree_float_") {
        return Err(VdbError::NotFloat {
            name: name.to_owned(),
            grid_type: descriptor.grid_type.clone(),
        });
    }
    let bbox = |field: &str| match descriptor.meta_data.0.get(field) {
        Some(vdb_rs::MetadataValue::Vec3i(v)) => Ok([v.x, v.y, v.z].map(i64::from)),
        _ => Err(VdbError::Reader(format!("the grid has no {field}"))),
    };
    let (low, high) = (bbox("file_bbox_min")?, bbox("file_bbox_max")?);
    // One voxel of background on every side.
    let origin = low.map(|v| v - 1);
    let mut resolution = [0usize; 3];
    for axis in 0..3 {
        let extent = high[axis] - low[axis] + 3;
        resolution[axis] = usize::try_from(extent).map_err(|_| {
            VdbError::Reader(format!("its bounding box is inverted along axis {axis}"))
        })?;
    }
    let values = DensityGrid::value_count(resolution, 1).map_err(VolumeError::Grid)?;
    let needed = (values as u64).saturating_mul(4);
    if needed > max_bytes {
        return Err(VolumeError::TooLarge {
            needed,
            allowed: max_bytes,
        }
        .into());
    }
    let grid = vdb.read_grid::<f32>(name).map_err(reader_error)?;
    let (scale, translation) = match &grid.transform {
        vdb_rs::Map::UniformScaleMap { scale_values, .. } => (*scale_values, [0.0; 3]),
        vdb_rs::Map::ScaleTranslateMap {
            scale_values,
            translation,
            ..
        } => (*scale_values, [translation.x, translation.y, translation.z]),
    };
    let scale = [scale.x, scale.y, scale.z];
    let mut data = vec![0.0_f32; values];
    let [nx, ny, nz] = resolution;
    let mut fill = |corner: [i64; 3], size: i64, value: f32| {
        let local = |axis: usize, offset: i64| corner[axis] + offset - origin[axis];
        for dz in 0..size {
            let z = local(2, dz);
            if z < 0 || z >= nz as i64 {
                continue;
            }
            for dy in 0..size {
                let y = local(1, dy);
                if y < 0 || y >= ny as i64 {
                    continue;
                }
                for dx in 0..size {
                    let x = local(0, dx);
                    if x < 0 || x >= nx as i64 {
                        continue;
                    }
                    data[((z as usize * ny) + y as usize) * nx + x as usize] = value;
                }
            }
        }
    };
    for (coord, value, level) in grid.iter() {
        let corner = [coord.x, coord.y, coord.z].map(|c| c.round() as i64);
        let size = match level {
            vdb_rs::VdbLevel::Voxel => 1,
            vdb_rs::VdbLevel::Node3 => 8,
            vdb_rs::VdbLevel::Node4 => 128,
        };
        fill(corner, size, value);
    }
    // Voxel i's centre is at i·scale + translation; the box reaches half a voxel past the ends.
    let corner = |index: [i64; 3], half: f64| {
        DVec3::new(
            (index[0] as f64 + half) * scale[0] + translation[0],
            (index[1] as f64 + half) * scale[1] + translation[1],
            (index[2] as f64 + half) * scale[2] + translation[2],
        )
    };
    let end = [0, 1, 2].map(|axis| origin[axis] + resolution[axis] as i64 - 1);
    let (a, b) = (corner(origin, -0.5), corner(end, 0.5));
    Ok(DensityGrid::new(resolution, 1, a.min(b), a.max(b), data).map_err(VolumeError::Grid)?)
}

/// An OpenVDB file that could not be read: the file and what is wrong.
#[derive(Debug, Error)]
#[error("{path}: {reason}")]
pub struct VdbLoadError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub reason: VdbError,
}

/// Which majorant a ray through a grid gets, as renderers build them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeMajorant {
    /// The grid's largest value everywhere (Mitsuba 3's heterogeneous medium).
    Global,
    /// pbrt-v4's majorant grid of `N³` cells, walked by a 3D DDA along the ray.
    Grid(usize),
    /// The ray's own grid of equal cells along it, fitted to the density (nullscope's).
    Fitted(usize),
}

impl VolumeMajorant {
    /// A short name: `global`, `grid 16³`, `fitted 32`.
    pub fn name(&self) -> String {
        match self {
            Self::Global => "global maximum".to_owned(),
            Self::Grid(n) => format!("majorant grid {n}³"),
            Self::Fitted(n) => format!("fitted along the ray, {n} cells"),
        }
    }
}

/// A ray through a grid as a scene: what the CLI's `--ray` and the app's volume view make.
#[derive(Clone, Debug)]
pub struct VolumeRay {
    /// The scene along the ray: its extinction is the grid's density (times `scale`) as cubic
    /// pieces, and its majorant the one asked for.
    pub file: SceneFile,
    /// The distance from the ray's start to where it enters the box.
    pub t_entry: f64,
    /// Cells of the majorant grid the ray crosses (one for the global maximum).
    pub cells_crossed: usize,
}

/// The scene along `ray` through `grid`, its density times `scale`, under `majorant`, on the
/// albedo of `base`.
pub fn scene_of_ray(
    grid: &DensityGrid,
    ray: &Ray,
    scale: f64,
    majorant: VolumeMajorant,
    base: &SceneFile,
) -> Result<VolumeRay, GridError> {
    scene_of_ray_with(grid, None, ray, scale, majorant, base)
}

/// [`scene_of_ray`] with pbrt's majorant grid already built (`cells`, when its resolution is the
/// one `majorant` names): a ray that moves every frame then costs its own profile and DDA
/// alone, not a pass over every voxel.
pub fn scene_of_ray_with(
    grid: &DensityGrid,
    cells: Option<&MajorantGrid>,
    ray: &Ray,
    scale: f64,
    majorant: VolumeMajorant,
    base: &SceneFile,
) -> Result<VolumeRay, GridError> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(GridError::Ray {
            reason: format!("density scale {scale}: give a finite number above 0"),
        });
    }
    let clipped = grid.clip(ray)?;
    let breaks = grid.ray_breaks(&clipped);
    let rows = |channel: usize| {
        grid.ray_pieces(&clipped, &breaks, channel)
            .into_iter()
            .map(|piece| {
                let [c0, c1, c2, c3] = piece.coefficients.map(|c| c * scale);
                [piece.t0, piece.t1, c0, c1, c2, c3]
            })
            .collect::<Vec<_>>()
    };
    let extinction = if grid.channels() == 3 {
        let [r, g, b] = [rows(0), rows(1), rows(2)];
        ComponentSpec::PiecewiseCubicRgb(
            r.iter()
                .zip(&g)
                .zip(&b)
                .map(|((r, g), b)| {
                    let coefficients = |row: &[f64; 6]| [row[2], row[3], row[4], row[5]];
                    (
                        r[0],
                        r[1],
                        [coefficients(r), coefficients(g), coefficients(b)],
                    )
                })
                .collect(),
        )
    } else {
        ComponentSpec::PiecewiseCubic(rows(0))
    };
    let (majorant_spec, cells_crossed) = match majorant {
        VolumeMajorant::Global => (MajorantSpec::Constant(grid.max_value(None) * scale), 1),
        VolumeMajorant::Grid(n) => {
            let built;
            let majorant_grid = match cells {
                Some(cells) if cells.resolution() == n => cells,
                _ => {
                    built = MajorantGrid::new(grid, n, None)?;
                    &built
                }
            };
            let cells = majorant_grid.segments(&clipped);
            let count = cells.len();
            let segments = cells
                .into_iter()
                .map(|cell| [cell.t_min, cell.t_max, cell.sigma_maj * scale])
                .collect();
            (MajorantSpec::Segments(segments), count)
        }
        VolumeMajorant::Fitted(cells) => (MajorantSpec::Grid { cells, scale: 1.0 }, cells),
    };
    let mut file = base.clone();
    file.name = format!("the ray through a density grid ({})", majorant.name());
    file.length = clipped.length;
    file.extinction = vec![extinction];
    file.albedo = match &base.albedo {
        AlbedoSpec::Constant(value) => AlbedoSpec::Constant(*value),
        AlbedoSpec::PerComponent(values) => {
            AlbedoSpec::Constant(values.first().copied().unwrap_or(1.0))
        }
        AlbedoSpec::PerComponentRgb(_) => AlbedoSpec::Constant(1.0),
    };
    file.majorant = majorant_spec;
    file.control = Default::default();
    // A light placed for another ray would be anywhere here.
    file.light = None;
    Scene::new(file.clone()).map_err(|error| GridError::Ray {
        reason: format!("makes a scene that does not check: {error}"),
    })?;
    Ok(VolumeRay {
        file,
        t_entry: clipped.t_entry,
        cells_crossed,
    })
}

/// One majorant structure on a ray through a grid, by the closed forms: what it costs the
/// trackers that walk under it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MajorantRow {
    /// The structure ([`VolumeMajorant::name`]).
    pub majorant: String,
    /// `∫μ̄` along the ray: the expected tentative collisions of a walk that crosses it all.
    pub integral: f64,
    /// `∫μt / ∫μ̄`: the share of tentative collisions that are real.
    pub efficiency: f64,
    /// Cells of the structure the ray crosses (DDA steps of a walk that crosses it all).
    pub cells_crossed: usize,
    /// The estimators under it: variance, lookups and their product, from the closed forms.
    pub methods: Vec<MajorantMethod>,
}

/// One estimator's closed-form variance and cost under one majorant structure.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MajorantMethod {
    /// The method's name.
    pub method: &'static str,
    /// The variance of one walk's estimate of `T(L)`.
    pub variance: f64,
    /// Expected lookups of `μt` per walk.
    pub lookups: f64,
    /// `variance × lookups`: lower is better.
    pub variance_times_cost: f64,
}

/// The estimators [`compare_majorants`] weighs: delta tracking's escape indicator, ratio
/// tracking and residual ratio tracking.
pub const MAJORANT_METHODS: [crate::walk::methods::Method; 3] = [
    crate::walk::methods::Method::Delta,
    crate::walk::methods::Method::Ratio,
    crate::walk::methods::Method::ResidualRatio,
];

/// The majorants `structures` side by side on `ray` through `grid` (density times `scale`):
/// their `∫μ̄`, efficiency and cells crossed, and what [`MAJORANT_METHODS`] cost under each, from
/// the closed forms (no walks). The estimators' closed forms are grey only: on a chromatic grid
/// each row's list of methods is empty.
pub fn compare_majorants(
    grid: &DensityGrid,
    ray: &Ray,
    scale: f64,
    structures: &[VolumeMajorant],
    base: &SceneFile,
) -> Result<Vec<MajorantRow>, GridError> {
    use crate::walk::exact::References;
    use crate::walk::methods::RunOptions;
    let mut rows = Vec::with_capacity(structures.len());
    for &structure in structures {
        let volume = scene_of_ray(grid, ray, scale, structure, base)?;
        let scene = Scene::new(volume.file).map_err(|error| GridError::Ray {
            reason: error.to_string(),
        })?;
        let diagnostics = crate::media::majorant::MajorantDiagnostics::over(
            scene.media.as_slice(),
            &scene.majorant,
        );
        let options = RunOptions {
            allow_bias: true,
            ..RunOptions::default()
        };
        let mut methods = Vec::new();
        if let Ok(setup) = scene.setup(&options) {
            let setup = std::sync::Arc::new(setup);
            let references = References::new(&setup);
            for method in MAJORANT_METHODS {
                let Ok(prepared) = method.prepare(&setup) else {
                    continue;
                };
                let expected = prepared.expected(&references);
                if let (Some(variance), Some(lookups)) = (expected.variance, expected.lookups) {
                    methods.push(MajorantMethod {
                        method: method.name(),
                        variance,
                        lookups,
                        variance_times_cost: variance * lookups,
                    });
                }
            }
        }
        rows.push(MajorantRow {
            majorant: structure.name(),
            integral: diagnostics.integral,
            efficiency: diagnostics.efficiency,
            cells_crossed: volume.cells_crossed,
            methods,
        });
    }
    Ok(rows)
}

/// An axis of the grid's world space.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z (the default view looks down it).
    #[default]
    Z,
}

impl Axis {
    /// Its index: 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Self::X => 0,
            Self::Y => 1,
            Self::Z => 2,
        }
    }

    /// The two other axes, in order: the projection's horizontal and vertical.
    pub fn others(self) -> [usize; 2] {
        match self {
            Self::X => [1, 2],
            Self::Y => [0, 2],
            Self::Z => [0, 1],
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }
}

/// How a projection folds the voxels along its axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fold {
    /// The largest value along the axis.
    #[default]
    Max,
    /// The sum of values times the voxel's length: the optical depth through voxel centres.
    Sum,
}

/// The grid seen along one axis: one value per voxel column, the horizontal axis the first of
/// [`Axis::others`], row 0 at its least coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct Projection {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `values[row·width + column]`.
    pub values: Vec<f32>,
    /// The largest value.
    pub max: f32,
}

/// The grid seen along `axis`, each column folded by `fold`, over every channel's largest.
pub fn projection(grid: &DensityGrid, axis: Axis, fold: Fold) -> Projection {
    let resolution = grid.resolution();
    let [u, v] = axis.others();
    let (width, height, depth) = (resolution[u], resolution[v], resolution[axis.index()]);
    let voxel = (grid.max()[axis.index()] - grid.min()[axis.index()]) / depth as f64;
    let mut values = vec![0.0_f32; width * height];
    for row in 0..height {
        for column in 0..width {
            let mut folded = 0.0_f64;
            for k in 0..depth {
                let mut index = [0i64; 3];
                index[u] = column as i64;
                index[v] = row as i64;
                index[axis.index()] = k as i64;
                let value = (0..grid.channels())
                    .map(|c| grid.sample(index[0], index[1], index[2], c))
                    .fold(0.0, f64::max);
                folded = match fold {
                    Fold::Max => folded.max(value),
                    Fold::Sum => folded + value * voxel,
                };
            }
            values[row * width + column] = folded as f32;
        }
    }
    let max = values.iter().copied().fold(0.0, f32::max);
    Projection {
        width,
        height,
        values,
        max,
    }
}

/// The efficiency `∫μt / ∫μ̄` of one majorant structure for rays along an axis, one per pixel
/// of the projection.
#[derive(Clone, Debug, PartialEq)]
pub struct CostMap {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `efficiency[row·width + column]`; NaN where `∫μ̄ = 0` (nothing to walk).
    pub efficiency: Vec<f32>,
    /// `∫μt / ∫μ̄` over all the rays together: the share of all tentative collisions that are
    /// real.
    pub overall: f64,
}

/// The cost map of `structure` over `width × height` rays along `axis` through `grid` (each
/// through its pixel's centre, the densest channel's density), on every core. `done` counts
/// the rows finished, for a progress bar; `stop`, once set, ends it early with `None`.
pub fn cost_map(
    grid: &DensityGrid,
    axis: Axis,
    structure: VolumeMajorant,
    size: [usize; 2],
    done: &std::sync::atomic::AtomicUsize,
    stop: Option<&std::sync::atomic::AtomicBool>,
) -> Result<Option<CostMap>, GridError> {
    use rayon::prelude::*;
    use std::sync::atomic::Ordering;
    let [width, height] = size;
    if width == 0 || height == 0 || width > 4096 || height > 4096 {
        return Err(GridError::Ray {
            reason: format!("cost map of {width}×{height} pixels: give 1 to 4096 each way"),
        });
    }
    let majorant_grid = match structure {
        VolumeMajorant::Grid(n) => Some(MajorantGrid::new(grid, n, None)?),
        _ => None,
    };
    let global = grid.max_value(None);
    let [u, v] = axis.others();
    let a = axis.index();
    let (min, max) = (grid.min(), grid.max());
    let channel = densest_channel(grid);
    let rows: Option<Vec<(Vec<f32>, f64, f64)>> = (0..height)
        .into_par_iter()
        .map(|row| {
            if stop.is_some_and(|stop| stop.load(Ordering::Relaxed)) {
                return None;
            }
            let mut efficiency = Vec::with_capacity(width);
            let (mut real, mut tentative) = (0.0, 0.0);
            for column in 0..width {
                let mut entry = DVec3::ZERO;
                entry[u] = min[u] + (max[u] - min[u]) * (column as f64 + 0.5) / width as f64;
                entry[v] = min[v] + (max[v] - min[v]) * (row as f64 + 0.5) / height as f64;
                entry[a] = min[a];
                let mut direction = DVec3::ZERO;
                direction[a] = 1.0;
                let clipped = crate::media::grid::ClippedRay {
                    entry,
                    direction,
                    t_entry: 0.0,
                    length: max[a] - min[a],
                };
                let depth = grid.depth_along_axis(entry, a, channel);
                let bound = match (structure, &majorant_grid) {
                    (VolumeMajorant::Grid(_), Some(cells)) => cells
                        .segments(&clipped)
                        .iter()
                        .map(|cell| cell.sigma_maj * (cell.t_max - cell.t_min))
                        .sum(),
                    (VolumeMajorant::Fitted(cells), _) => {
                        let Ok(profile) = grid.ray_profile(&clipped, channel) else {
                            efficiency.push(f32::NAN);
                            continue;
                        };
                        let step = clipped.length / cells.max(1) as f64;
                        (0..cells.max(1))
                            .map(|k| {
                                let t0 = step * k as f64;
                                profile.max_on(t0, t0 + step) * step
                            })
                            .sum()
                    }
                    _ => global * clipped.length,
                };
                real += depth;
                tentative += bound;
                efficiency.push(if bound > 0.0 {
                    (depth / bound) as f32
                } else {
                    f32::NAN
                });
            }
            done.fetch_add(1, Ordering::Relaxed);
            Some((efficiency, real, tentative))
        })
        .collect();
    let Some(rows) = rows else {
        return Ok(None);
    };
    let (real, tentative) = rows
        .iter()
        .fold((0.0, 0.0), |(r, t), row| (r + row.1, t + row.2));
    Ok(Some(CostMap {
        width,
        height,
        efficiency: rows.into_iter().flat_map(|row| row.0).collect(),
        overall: if tentative > 0.0 {
            real / tentative
        } else {
            f64::NAN
        },
    }))
}

/// The channel with the largest value (0 for a grey grid): the one a shared majorant bounds
/// most tightly.
fn densest_channel(grid: &DensityGrid) -> usize {
    (0..grid.channels())
        .max_by(|&a, &b| grid.max_value(Some(a)).total_cmp(&grid.max_value(Some(b))))
        .unwrap_or(0)
}

/// Whether `path` names a volume file by its extension (`.vol` or `.vdb`).
pub fn is_volume_path(path: &Path) -> bool {
    path.extension().is_some_and(|extension| {
        extension.eq_ignore_ascii_case("vol") || extension.eq_ignore_ascii_case("vdb")
    })
}

/// Whether `path` names an OpenVDB file by its extension (`.vdb`).
pub fn is_vdb_path(path: &Path) -> bool {
    path.extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("vdb"))
}

/// A density grid from a volume file: Mitsuba's `.vol`, or an OpenVDB `.vdb` (grid `grid_name`,
/// default `density`) where this build reads them, in this process (`load_vdb`, with the `vdb`
/// feature: a damaged `.vdb` may abort it; the command line and the app read them in a child
/// process).
pub fn load_volume(
    path: &Path,
    grid_name: Option<&str>,
    max_bytes: u64,
) -> Result<DensityGrid, Box<dyn std::error::Error + Send + Sync>> {
    if is_vdb_path(path) {
        #[cfg(feature = "vdb")]
        return Ok(load_vdb(path, grid_name, max_bytes)?);
        #[cfg(not(feature = "vdb"))]
        return Err(format!(
            "{}: this build reads no OpenVDB files (the native one does); convert it to .vol",
            path.display()
        )
        .into());
    }
    let _ = grid_name;
    Ok(load_vol(path, max_bytes)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::services::scene::Preset;

    fn small_grid(channels: usize) -> DensityGrid {
        let [nx, ny, nz] = [4, 3, 5];
        let data = (0..nx * ny * nz * channels)
            .map(|i| 0.1 + ((i * 37) % 17) as f32 * 0.2)
            .collect();
        DensityGrid::new(
            [nx, ny, nz],
            channels,
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 1.5, 2.5),
            data,
        )
        .unwrap()
    }

    #[test]
    fn a_written_vol_reads_back_the_same_grid() {
        for channels in [1, 3] {
            let grid = small_grid(channels);
            let bytes = vol_bytes(&grid);
            assert_eq!(bytes.len(), VOL_HEADER_BYTES + 4 * 60 * channels);
            assert_eq!(parse_vol(&bytes, DEFAULT_MAX_GRID_BYTES).unwrap(), grid);
        }
    }

    #[test]
    fn bad_files_get_one_clear_error_each() {
        let good = vol_bytes(&small_grid(1));
        let error = |bytes: &[u8]| {
            parse_vol(bytes, DEFAULT_MAX_GRID_BYTES)
                .unwrap_err()
                .to_string()
        };
        let mut magic = good.clone();
        magic[0] = b'X';
        assert!(
            error(&magic).contains("not a Mitsuba .vol"),
            "{}",
            error(&magic)
        );
        let mut version = good.clone();
        version[3] = 2;
        assert!(error(&version).contains("version 2"));
        let mut encoding = good.clone();
        encoding[4] = 3;
        assert!(error(&encoding).contains("uint8"), "{}", error(&encoding));
        assert!(error(&good[..good.len() - 4]).contains("truncated"));
        assert!(error(&good[..20]).contains("truncated"));
        let mut trailing = good.clone();
        trailing.push(0);
        assert!(error(&trailing).contains("after"));
        let mut negative = good.clone();
        negative[8..12].copy_from_slice(&(-4_i32).to_le_bytes());
        assert!(error(&negative).contains("xres = -4"));
        let mut huge = good.clone();
        for at in [8, 12, 16] {
            huge[at..at + 4].copy_from_slice(&i32::MAX.to_le_bytes());
        }
        assert!(error(&huge).contains("more than"), "{}", error(&huge));
        let mut empty = good.clone();
        empty[12..16].copy_from_slice(&0_i32.to_le_bytes());
        assert!(error(&empty).contains("empty"));
        let mut nan = good.clone();
        nan[VOL_HEADER_BYTES + 8..VOL_HEADER_BYTES + 12].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(error(&nan).contains("voxel (2, 0, 0)"), "{}", error(&nan));
        let mut negative_density = good.clone();
        negative_density[VOL_HEADER_BYTES..VOL_HEADER_BYTES + 4]
            .copy_from_slice(&(-1.0_f32).to_le_bytes());
        assert!(error(&negative_density).contains("negative"));
        let mut inverted = good.clone();
        inverted[36..40].copy_from_slice(&(-1.0_f32).to_le_bytes());
        assert!(error(&inverted).contains("inverted"));
        let limited = parse_vol(&good, 100).unwrap_err().to_string();
        assert!(limited.contains("--max-grid-mb"), "{limited}");
        assert!(error(b"").contains("not a Mitsuba") || error(b"").contains("truncated"));
    }

    #[test]
    fn the_scene_of_a_ray_has_the_grid_exact_optical_depth() {
        let base = Preset::default_file().unwrap();
        let grid = small_grid(1);
        let ray = Ray::parse("-0.5,0.2,0.3:2.5,1.3,2.2").unwrap();
        for majorant in [
            VolumeMajorant::Global,
            VolumeMajorant::Grid(4),
            VolumeMajorant::Fitted(16),
        ] {
            let volume = scene_of_ray(&grid, &ray, 2.0, majorant, &base).unwrap();
            let scene = Scene::new(volume.file.clone()).unwrap();
            let medium = scene.media.channel(0);
            let clipped = grid.clip(&ray).unwrap();
            let profile = grid.ray_profile(&clipped, 0).unwrap();
            assert!(
                (medium.total_optical_depth() - 2.0 * profile.total_optical_depth()).abs()
                    <= 1e-12 * medium.total_optical_depth()
            );
            let diagnostics = crate::media::majorant::MajorantDiagnostics::over(
                scene.media.as_slice(),
                &scene.majorant,
            );
            assert!(
                diagnostics.bound.bounding && diagnostics.bound.guaranteed,
                "{majorant:?}"
            );
        }
        let chromatic =
            scene_of_ray(&small_grid(3), &ray, 1.0, VolumeMajorant::Grid(2), &base).unwrap();
        assert!(chromatic.file.is_chromatic());
        assert!(Scene::new(chromatic.file).unwrap().is_chromatic());
    }

    #[test]
    fn the_cost_map_ranks_the_structures_and_stops_when_asked() {
        use std::sync::atomic::{AtomicBool, AtomicUsize};
        let grid = small_grid(1);
        let done = AtomicUsize::new(0);
        let map = |structure| {
            cost_map(&grid, Axis::Z, structure, [12, 9], &done, None)
                .unwrap()
                .unwrap()
        };
        let (global, cells, fitted) = (
            map(VolumeMajorant::Global),
            map(VolumeMajorant::Grid(4)),
            map(VolumeMajorant::Fitted(64)),
        );
        assert_eq!(global.efficiency.len(), 12 * 9);
        for index in 0..global.efficiency.len() {
            let (g, c, f) = (
                global.efficiency[index],
                cells.efficiency[index],
                fitted.efficiency[index],
            );
            // Every structure bounds, so every efficiency is at most 1; a finer structure
            // wastes less.
            assert!(g > 0.0 && g <= c + 1e-6 && c <= 1.0 + 1e-6, "{g} {c}");
            assert!(f <= 1.0 + 1e-6 && f > 0.0, "{f}");
        }
        assert!(global.overall < cells.overall);
        assert_eq!(done.load(std::sync::atomic::Ordering::Relaxed), 27);
        // One pixel's efficiency is the ray's own ∫μt / ∫μ̄ by the scene of that ray.
        let base = Preset::default_file().unwrap();
        let ray = Ray::parse(
            "0.0833333333333333,0.0833333333333333,-1:0.0833333333333333,0.0833333333333333,3",
        )
        .unwrap();
        let scene = Scene::new(
            scene_of_ray(&grid, &ray, 1.0, VolumeMajorant::Grid(4), &base)
                .unwrap()
                .file,
        )
        .unwrap();
        let diagnostics = crate::media::majorant::MajorantDiagnostics::over(
            scene.media.as_slice(),
            &scene.majorant,
        );
        assert!((f64::from(cells.efficiency[0]) - diagnostics.efficiency).abs() < 1e-6);
        let stop = AtomicBool::new(true);
        let stopped = cost_map(
            &grid,
            Axis::X,
            VolumeMajorant::Global,
            [4, 4],
            &done,
            Some(&stop),
        )
        .unwrap();
        assert!(stopped.is_none());
        assert!(cost_map(&grid, Axis::X, VolumeMajorant::Global, [0, 4], &done, None).is_err());
    }

    #[test]
    fn projections_fold_each_column() {
        let grid = small_grid(1);
        let max = projection(&grid, Axis::Y, Fold::Max);
        let sum = projection(&grid, Axis::Y, Fold::Sum);
        assert_eq!((max.width, max.height), (4, 5));
        let column: Vec<f64> = (0..3).map(|y| grid.sample(2, y, 3, 0)).collect();
        let expected_max = column.iter().copied().fold(0.0, f64::max);
        let expected_sum: f64 = column.iter().sum::<f64>() * 0.5;
        assert!((f64::from(max.values[3 * 4 + 2]) - expected_max).abs() < 1e-6);
        assert!((f64::from(sum.values[3 * 4 + 2]) - expected_sum).abs() < 1e-5);
    }
}
