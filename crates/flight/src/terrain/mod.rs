//! Terrain under a flown path, checked conservatively: a grid of elevation posts behind the
//! [`TerrainGrid`] trait (a shell reads the DEM; the core never sees GDAL) and the path check
//! that holds each cell the path crosses at its highest corner.

pub mod clearance;
pub mod grid;
pub mod pooled;

pub use clearance::{
    first_below, path_clearance, CellWalk, ClearanceError, CriticalPoint, PathClearance, PathPoint,
    QualitySettings, WalkCells, COARSE_CELL_M,
};
pub use grid::{Cell, GridGeometry, TerrainGrid};
pub use pooled::PooledGrid;
