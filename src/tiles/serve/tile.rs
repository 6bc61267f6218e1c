//! A cached tile: what it is (its key: snapshot generation, map, address, size, layer, terrain
//! check and configured airspeeds) and its encoded bytes with their ETag.

use super::cache::Weigh;
use crate::flight::Speeds;
use crate::tiles::grid::tilejson::Layer;

/// What a cached tile is.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct TileKey {
    /// Generation of the catalogue snapshot the tile is drawn from.
    pub generation: u64,
    /// Aircraft id.
    pub aircraft: String,
    /// Wind case id.
    pub wind_case: String,
    /// `z`, `x`, `y`.
    pub zxy: (u8, u32, u32),
    /// Pixels per side.
    pub size: u32,
    /// Colour, Terrarium or terrain-RGB.
    pub layer: Layer,
    /// The terrain the values keep their clearances over; `None`: flat earth.
    pub terrain: Option<TerrainKey>,
    /// The configured airspeeds the map flies.
    pub speeds: SpeedsKey,
}

/// The configured airspeeds a map flies (method §14.16), as bits so the key is exact; both
/// `None`: the model's own speeds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct SpeedsKey {
    /// The fixed glide speed, m/s EAS, as bits.
    pub glide_eas_bits: Option<u64>,
    /// The turn speed, m/s EAS, as bits.
    pub turn_eas_bits: Option<u64>,
}

impl SpeedsKey {
    /// The key of `speeds`.
    pub fn of(speeds: &Speeds) -> Self {
        SpeedsKey {
            glide_eas_bits: speeds.glide_eas_mps.map(f64::to_bits),
            turn_eas_bits: speeds.turn_eas_mps.map(f64::to_bits),
        }
    }

    /// Bytes hashed into a tile's ETag with its pixels, so two speed policies never share a
    /// tag: none for the model's own speeds (their tags are as they always were).
    pub fn etag_salt(&self) -> Vec<u8> {
        let mut salt = Vec::new();
        for (tag, bits) in [(b'g', self.glide_eas_bits), (b't', self.turn_eas_bits)] {
            if let Some(bits) = bits {
                salt.push(tag);
                salt.extend_from_slice(&bits.to_le_bytes());
            }
        }
        salt
    }
}

/// What a terrain-aware tile was checked against: the DEM and the clearances (their bits, so the
/// key is exact).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct TerrainKey {
    /// The DEM's path.
    pub dem: String,
    /// `terrain_clearance_m`, as bits.
    pub en_route_bits: u64,
    /// `circuit_clearance_m`, as bits.
    pub circuit_bits: u64,
}

impl TerrainKey {
    /// Bytes hashed into the tile's ETag with its pixels, so two checks never share a tag.
    pub fn etag_salt(&self) -> Vec<u8> {
        let mut salt = self.dem.as_bytes().to_vec();
        salt.extend_from_slice(&self.en_route_bits.to_le_bytes());
        salt.extend_from_slice(&self.circuit_bits.to_le_bytes());
        salt
    }
}

/// An encoded tile and its ETag (of its pixels, so re-encoding keeps it).
#[derive(Debug)]
pub struct Tile {
    /// The entity tag, `W/"…"`.
    pub etag: String,
    /// The PNG file.
    pub png: Vec<u8>,
}

impl Weigh for Tile {
    fn weight_bytes(&self) -> usize {
        self.png.len() + self.etag.len()
    }
}
