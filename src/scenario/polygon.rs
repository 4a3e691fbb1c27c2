//! Polygon shapes: a cell is in the shape when its centre lies inside the polygon under the
//! chosen fill rule, or on its boundary.
//!
//! Exact integer arithmetic in doubled coordinates: vertices `(x, y)` become `(2x, 2y)` and
//! the centre of cell `(cx, cy)` becomes `(2cx+1, 2cy+1)`. A centre's y is odd and a vertex's
//! y even, so a horizontal ray through a centre never meets a vertex and the crossing count
//! has no degenerate cases. No floats, so every machine fills the same cells.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
/// Which cells a polygon covers.
pub enum Fill {
    /// Inside when the winding number is not zero: a self-intersecting star is solid.
    NonZero,
    /// Inside when a ray crosses the boundary an odd number of times: a star gets a hole.
    EvenOdd,
}

/// Largest coordinate magnitude accepted (keeps every product well inside i64).
pub const MAX_COORD: i64 = 1 << 20;

/// The cells `(x, y)` (in polygon coordinates) inside the polygon, row-major.
pub fn rasterize(vertices: &[(i64, i64)], fill: Fill) -> Vec<(i64, i64)> {
    if vertices.len() < 3 {
        return Vec::new();
    }
    let xmin = vertices.iter().map(|v| v.0).min().unwrap_or(0);
    let xmax = vertices.iter().map(|v| v.0).max().unwrap_or(0);
    let ymin = vertices.iter().map(|v| v.1).min().unwrap_or(0);
    let ymax = vertices.iter().map(|v| v.1).max().unwrap_or(0);
    let mut out = Vec::new();
    for cy in ymin..ymax {
        for cx in xmin..xmax {
            if inside(vertices, fill, (2 * cx + 1, 2 * cy + 1)) {
                out.push((cx, cy));
            }
        }
    }
    out
}

fn inside(v: &[(i64, i64)], fill: Fill, p: (i64, i64)) -> bool {
    let mut winding = 0i64;
    let mut crossings = 0u32;
    for i in 0..v.len() {
        let a = (2 * v[i].0, 2 * v[i].1);
        let b = (2 * v[(i + 1) % v.len()].0, 2 * v[(i + 1) % v.len()].1);
        let cross = (b.0 - a.0) * (p.1 - a.1) - (p.0 - a.0) * (b.1 - a.1);
        let on_segment = cross == 0
            && p.0 >= a.0.min(b.0)
            && p.0 <= a.0.max(b.0)
            && p.1 >= a.1.min(b.1)
            && p.1 <= a.1.max(b.1);
        if on_segment {
            return true;
        }
        // The crossing of this edge with the ray from p towards +x lies to the right of p
        // exactly when the cross product has the sign of the edge's y direction.
        if a.1 <= p.1 && p.1 < b.1 && cross > 0 {
            winding += 1;
            crossings += 1;
        } else if b.1 <= p.1 && p.1 < a.1 && cross < 0 {
            winding -= 1;
            crossings += 1;
        }
    }
    match fill {
        Fill::NonZero => winding != 0,
        Fill::EvenOdd => crossings % 2 == 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_fills_its_cells() {
        let sq = [(0, 0), (3, 0), (3, 2), (0, 2)];
        assert_eq!(rasterize(&sq, Fill::NonZero).len(), 6);
        assert_eq!(rasterize(&sq, Fill::EvenOdd).len(), 6);
        // Orientation does not matter.
        let rev: Vec<_> = sq.iter().rev().copied().collect();
        assert_eq!(rasterize(&rev, Fill::NonZero).len(), 6);
    }

    #[test]
    fn star_centre_depends_on_fill_rule() {
        let star = [(20, 0), (32, 36), (1, 14), (39, 14), (8, 36)];
        let nz = rasterize(&star, Fill::NonZero);
        let eo = rasterize(&star, Fill::EvenOdd);
        assert!(nz.contains(&(20, 20)));
        assert!(!eo.contains(&(20, 20)));
        assert!(nz.len() > eo.len());
    }
}
