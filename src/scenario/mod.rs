//! Scenarios: the world a run starts from, loaded from TOML (`specs/*.toml`) or from a bare
//! PBM shape. Every rule for filling in what a file leaves out (margin, factories, bot starts,
//! bounds) lives here, so a scenario value is complete and a trace can embed it whole.
//!
//! The TOML form, every key optional except `[shape]`:
//!
//! ```toml
//! name = "square"          # default: the file stem
//! margin = 3               # free cells around the shape (default 3; 0 for an ASCII map)
//! width = 20               # grid size; default: the shape's size plus twice the margin
//! height = 20
//! bots = 4                 # default: the number of starts given, else 4
//! starts = [[1, 1]]        # bot start cells; the rest are placed next to the factories
//! factories = [[0, 0]]     # default: `F` cells of the map, else the four grid corners
//! obstacles = [[5, 5]]     # added to any `X` cells of the map
//! radius = 2               # sensing radius, Chebyshev (default 2)
//! max_ticks = 100000       # default: derived, see `Scenario::default_max_ticks`
//! deadlock_ticks = 200     # default: derived, see `Bounds`
//! livelock_ticks = 5000
//! cycle_ticks = 64         # a wait-for cycle this long is a deadlock (see `Bounds`)
//! controller = "paper:give-way=off"   # used when the command line names none
//! [shape]                  # exactly one of:
//! map = """                # '#' target, 'F' factory, 'X' obstacle, 'B' bot start, '.' free
//! ...
//! """
//! pbm = "shapes/x.pbm"     # P1 or P4, relative to this file; 1 = target
//! polygon = [[0,0],[9,0],[9,9]]   # integer vertices
//! fill = "nonzero"         # or "evenodd" (polygon only; default nonzero)
//! ```
//!
//! Coordinates in `starts`, `factories` and `obstacles` are grid coordinates. The shape is
//! placed with the top-left of its bounding box (a map's or bitmap's own top-left; a
//! polygon's leftmost and topmost filled cell) at `(margin, margin)`.

pub mod generate;
pub mod pbm;
pub mod polygon;

use crate::error::{InputError, line_col};
use crate::world::{Arena, CellId, Pos, Terrain};
use polygon::Fill;
use serde::{Deserialize, Serialize};
use std::path::Path;
use toml::Spanned;

/// Default number of bots when a scenario names none.
pub const DEFAULT_BOTS: u32 = 4;
/// Default sensing radius (SPEC §2).
pub const DEFAULT_RADIUS: u32 = 2;
/// Default margin around a bitmap or polygon shape.
pub const DEFAULT_MARGIN: u32 = 3;
/// Largest grid accepted, in cells.
pub const MAX_CELLS: u64 = 1 << 24;
/// Largest sensing radius accepted, in the TOML and on the command line alike.
pub const MAX_RADIUS: u32 = 1 << 12;
/// Most bots a scenario may have.
pub const MAX_BOTS: u32 = 1 << 16;

/// Progress bounds (SPEC §7). Derived from the grid unless the scenario or the command line
/// sets them; see [`Bounds::derive`] for the formulas.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Bounds {
    /// Ticks in which no bot achieves a move, load or drop, while work remains, before the
    /// run is declared deadlocked.
    pub deadlock_ticks: u64,
    /// Ticks without a successful drop, while work remains, before a run whose bots still
    /// move is declared livelocked.
    pub livelock_ticks: u64,
    /// Ticks a wait-for cycle among the same bots must last before it is a deadlock.
    pub cycle_ticks: u64,
}

impl Bounds {
    /// `deadlock_ticks = 2·(w + h) + 64`: longer than any bot waits for a neighbour to clear
    /// a cell when someone is still making progress elsewhere (a wait is bounded by the time
    /// another bot needs to cross the grid), yet short enough to stop a frozen swarm quickly.
    ///
    /// `livelock_ticks = 4·w·h + 256`: one delivery is a trip from a loading cell to the drop
    /// site and back, at most `2·w·h` moves even through a maze; twice that again leaves room
    /// for detours around other bots before calling the swarm's motion useless.
    ///
    /// `cycle_ticks = 64`: a controller may break a stand-off by backing off (the `paper`
    /// controller gives way after 18 waits with a coin flip per tick), so a cycle that lasts
    /// a moment is not yet a deadlock; one that outlives every reasonable back-off is. Set it
    /// to 1 to call every cycle a deadlock the moment it forms.
    pub fn derive(width: u32, height: u32) -> Self {
        let (w, h) = (u64::from(width), u64::from(height));
        Bounds {
            deadlock_ticks: 2 * (w + h) + 64,
            livelock_ticks: 4 * w * h + 256,
            cycle_ticks: 64,
        }
    }
}

/// A complete, self-contained scenario: everything the engine needs to start a run.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Scenario {
    /// A name for reports and corpus files (the file stem unless the file names one).
    pub name: String,
    /// The grid's terrain.
    pub arena: Arena,
    /// Start cell of each bot; its length is the bot count.
    pub starts: Vec<Pos>,
    /// Sensing radius (Chebyshev).
    pub radius: u32,
    /// Tick limit: a run still going after it times out.
    pub max_ticks: u64,
    /// The deadlock, livelock and cycle bounds.
    pub bounds: Bounds,
    /// The controller the scenario asks for (a spec such as `paper:give-way=off`), used when
    /// the command line names none. Not checked here: the controllers are the CLI's to know.
    pub controller: Option<String>,
}

impl Scenario {
    /// `max_ticks = 8 · (w + h) · targets + 1024`: a lone bot needs at most about `2·(w+h)`
    /// ticks per block on an open grid; four times that covers crowding and detours, so a
    /// healthy run never meets the limit and a stuck one is stopped by the progress bounds
    /// long before it.
    pub fn default_max_ticks(arena: &Arena) -> u64 {
        let (w, h) = (u64::from(arena.width()), u64::from(arena.height()));
        8 * (w + h) * arena.targets().len() as u64 + 1024
    }

    /// How many bots.
    pub fn bot_count(&self) -> u32 {
        self.starts.len() as u32
    }

    /// Whether a scenario that did not come through [`Scenario::load`] (one decoded from a
    /// trace) is one the engine can run: a valid arena with a factory and a target, 1 to
    /// [`MAX_BOTS`] bots on distinct open cells of the grid, a radius in `1..=MAX_RADIUS`
    /// and bounds of at least 1. Every index the engine and the renderers use trusts this.
    /// It does not ask whether the shape can be built (see [`Scenario::check_buildable`]):
    /// a trace may record a run of a world built by hand.
    pub fn validate(&self) -> Result<(), String> {
        let a = &self.arena;
        a.validate()?;
        if a.factories().is_empty() {
            return Err("the scenario has no factory".into());
        }
        if a.targets().is_empty() {
            return Err("the scenario has no target cells".into());
        }
        let n = self.starts.len();
        if n == 0 || n > MAX_BOTS as usize {
            return Err(format!("{n} bots (expected 1 to {MAX_BOTS})"));
        }
        let mut taken = fixedbitset::FixedBitSet::with_capacity(a.len() as usize);
        for (i, p) in self.starts.iter().enumerate() {
            if p.x >= a.width() || p.y >= a.height() {
                return Err(format!("bot {i} starts at {p}, off the grid"));
            }
            let c = a.id(*p);
            if !a.is_open(c) {
                return Err(format!("bot {i} starts at {p}, not a free or target cell"));
            }
            if taken.put(c as usize) {
                return Err(format!("two bots start on {p}"));
            }
        }
        if !(1..=MAX_RADIUS).contains(&self.radius) {
            return Err(format!(
                "radius {} (expected 1 to {MAX_RADIUS})",
                self.radius
            ));
        }
        let b = &self.bounds;
        if self.max_ticks == 0
            || b.deadlock_ticks == 0
            || b.livelock_ticks == 0
            || b.cycle_ticks == 0
        {
            return Err("a tick limit or progress bound of 0".into());
        }
        Ok(())
    }

    /// Refuses a shape no controller can build: every target cell must lie in a region of
    /// open cells (free or target, N4-connected, in the empty world) that holds a bot start
    /// and a factory's loading cell, so that some bot can fetch a block and carry it there.
    /// A target walled off by obstacles or factories would otherwise run until a progress
    /// bound and be blamed on the controller. Names the first unreachable target.
    pub fn check_buildable(&self) -> Result<(), String> {
        let a = &self.arena;
        const NONE: u32 = u32::MAX;
        let mut label = vec![NONE; a.len() as usize];
        let mut good: Vec<bool> = Vec::new();
        let mut queue: Vec<CellId> = Vec::new();
        for p in &self.starts {
            let s = a.id(*p);
            if label[s as usize] != NONE {
                continue;
            }
            let k = good.len() as u32;
            let (mut size, mut loading) = (0u64, false);
            label[s as usize] = k;
            queue.push(s);
            while let Some(c) = queue.pop() {
                size += 1;
                loading |= a.is_loading(c);
                for n in a.n4(c) {
                    if a.is_open(n) && label[n as usize] == NONE {
                        label[n as usize] = k;
                        queue.push(n);
                    }
                }
            }
            // A bot alone on one cell can drop nowhere (drops go into a neighbour).
            good.push(loading && size >= 2);
        }
        let ok = |t: CellId| {
            let k = label[t as usize];
            k != NONE && good[k as usize]
        };
        let cut: Vec<CellId> = a.targets().iter().copied().filter(|&t| !ok(t)).collect();
        match cut.first() {
            None => Ok(()),
            Some(&c) => Err(format!(
                "target cell {} (and {} more) cannot be reached by any bot from a factory's loading cells: no controller can build this shape",
                a.pos(c),
                cut.len() - 1
            )),
        }
    }

    /// Changes the bot count: keeps the first `n` starts, or adds default starts next to the
    /// factories for the new bots.
    pub fn set_bots(&mut self, n: u32) -> Result<(), String> {
        if n == 0 {
            return Err("bots must be at least 1".into());
        }
        if n > MAX_BOTS {
            return Err(format!("bots must be at most {MAX_BOTS}"));
        }
        if (n as usize) <= self.starts.len() {
            self.starts.truncate(n as usize);
            return Ok(());
        }
        let given: Vec<CellId> = self.starts.iter().map(|&p| self.arena.id(p)).collect();
        let all = default_starts(&self.arena, &given, n)?;
        self.starts = all.into_iter().map(|c| self.arena.pos(c)).collect();
        Ok(())
    }

    /// Loads a `.toml` scenario or a bare `.pbm` shape (which gets the default world).
    pub fn load(path: &Path) -> Result<Scenario, InputError> {
        let file = path.display().to_string();
        let bytes =
            std::fs::read(path).map_err(|e| InputError::new(&file, format!("cannot read: {e}")))?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let is_pbm = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("pbm"))
            || bytes.starts_with(b"P1")
            || bytes.starts_with(b"P4");
        if is_pbm {
            let bm = pbm::parse(&bytes).map_err(|e| pbm_error(&file, &bytes, e))?;
            let layer = Layer::from_bitmap(&bm);
            return build(stem, RawScenario::default(), layer)
                .map_err(|(_, msg)| InputError::new(&file, msg));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let off = e.utf8_error().valid_up_to();
            let s = String::from_utf8_lossy(e.as_bytes()).into_owned();
            InputError::at_offset(
                &file,
                &s,
                off,
                "not UTF-8 text (a TOML scenario or a PBM bitmap was expected)",
            )
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml(&file, &text, dir, stem)
    }

    /// Parses TOML text; `file` names it in errors, `dir` resolves a `pbm` shape path.
    pub fn from_toml(
        file: &str,
        text: &str,
        dir: &Path,
        default_name: String,
    ) -> Result<Scenario, InputError> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| match e.span() {
            Some(span) => InputError::at_offset(file, text, span.start, e.message()),
            None => InputError::new(file, e.message()),
        })?;
        let err_at = |span: std::ops::Range<usize>, msg: String| {
            InputError::at_offset(file, text, span.start, msg)
        };
        let shape = raw
            .shape
            .as_ref()
            .ok_or_else(|| InputError::new(file, "missing the [shape] table"))?;
        let shape_span = shape.span();
        let shape = shape.get_ref();
        let kinds = [
            shape.map.is_some(),
            shape.pbm.is_some(),
            shape.polygon.is_some(),
        ];
        if kinds.iter().filter(|&&k| k).count() != 1 {
            return Err(err_at(
                shape_span,
                "[shape] needs exactly one of `map`, `pbm`, `polygon`".into(),
            ));
        }
        if shape.fill.is_some() && shape.polygon.is_none() {
            let f = shape.fill.as_ref().map(|f| f.span()).unwrap_or(shape_span);
            return Err(err_at(f, "`fill` applies only to a `polygon` shape".into()));
        }
        let layer = if let Some(map) = &shape.map {
            Layer::from_map(file, text, map)?
        } else if let Some(p) = &shape.pbm {
            let path = dir.join(p.get_ref());
            let shown = path.display().to_string();
            let bytes = std::fs::read(&path)
                .map_err(|e| err_at(p.span(), format!("cannot read shape {shown}: {e}")))?;
            let bm = pbm::parse(&bytes).map_err(|e| pbm_error(&shown, &bytes, e))?;
            Layer::from_bitmap(&bm)
        } else {
            let poly = shape.polygon.as_ref().expect("checked above");
            let fill = match shape
                .fill
                .as_ref()
                .map(|f| (f.get_ref().as_str(), f.span()))
            {
                None | Some(("nonzero", _)) => Fill::NonZero,
                Some(("evenodd", _)) => Fill::EvenOdd,
                Some((other, span)) => {
                    return Err(err_at(
                        span,
                        format!("unknown fill rule {other:?}: expected \"nonzero\" or \"evenodd\""),
                    ));
                }
            };
            let verts: Vec<(i64, i64)> = poly.get_ref().iter().map(|v| (v[0], v[1])).collect();
            if verts.len() < 3 {
                return Err(err_at(
                    poly.span(),
                    "a polygon needs at least 3 vertices".into(),
                ));
            }
            if verts
                .iter()
                .any(|v| v.0.abs() > polygon::MAX_COORD || v.1.abs() > polygon::MAX_COORD)
            {
                return Err(err_at(
                    poly.span(),
                    format!(
                        "polygon coordinates must lie within ±{}",
                        polygon::MAX_COORD
                    ),
                ));
            }
            let xs = verts.iter().map(|v| v.0);
            let ys = verts.iter().map(|v| v.1);
            let area = (xs.clone().max().unwrap_or(0) - xs.min().unwrap_or(0)) as u64
                * (ys.clone().max().unwrap_or(0) - ys.min().unwrap_or(0)) as u64;
            if area > MAX_CELLS {
                return Err(err_at(
                    poly.span(),
                    format!("polygon bounding box exceeds {MAX_CELLS} cells"),
                ));
            }
            Layer::from_cells(polygon::rasterize(&verts, fill))
        };
        let name = raw.name.clone().unwrap_or(default_name);
        build(name, raw, layer).map_err(|(span, msg)| match span {
            Some(s) => err_at(s, msg),
            None => InputError::new(file, msg),
        })
    }
}

fn pbm_error(file: &str, bytes: &[u8], e: pbm::PbmError) -> InputError {
    // Header and plain data are text; a raw data offset is reported as a byte offset.
    let text_end = bytes
        .iter()
        .position(|b| !(b.is_ascii_graphic() || b.is_ascii_whitespace()))
        .unwrap_or(bytes.len());
    if e.offset <= text_end {
        let text = String::from_utf8_lossy(&bytes[..text_end]);
        let (l, c) = line_col(&text, e.offset);
        InputError::at(file, l, c, e.msg)
    } else {
        InputError::new(file, format!("byte {}: {}", e.offset, e.msg))
    }
}

type Xy = [i64; 2];

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    width: Option<Spanned<i64>>,
    height: Option<Spanned<i64>>,
    margin: Option<Spanned<i64>>,
    bots: Option<Spanned<i64>>,
    starts: Option<Spanned<Vec<Xy>>>,
    factories: Option<Spanned<Vec<Xy>>>,
    obstacles: Option<Spanned<Vec<Xy>>>,
    radius: Option<Spanned<i64>>,
    max_ticks: Option<Spanned<i64>>,
    deadlock_ticks: Option<Spanned<i64>>,
    livelock_ticks: Option<Spanned<i64>>,
    cycle_ticks: Option<Spanned<i64>>,
    controller: Option<Spanned<String>>,
    shape: Option<Spanned<RawShape>>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    map: Option<Spanned<String>>,
    pbm: Option<Spanned<String>>,
    polygon: Option<Spanned<Vec<Xy>>>,
    fill: Option<Spanned<String>>,
}

/// A shape before it is placed on the grid, in its own coordinates from `(0, 0)`.
struct Layer {
    width: u32,
    height: u32,
    targets: Vec<(u32, u32)>,
    factories: Vec<(u32, u32)>,
    obstacles: Vec<(u32, u32)>,
    starts: Vec<(u32, u32)>,
    /// True for an ASCII map: its default margin is 0, since it draws the whole world.
    is_map: bool,
}

impl Layer {
    fn from_bitmap(bm: &pbm::Bitmap) -> Layer {
        let mut targets = Vec::new();
        for y in 0..bm.height {
            for x in 0..bm.width {
                if bm.bits[(y * bm.width + x) as usize] {
                    targets.push((x, y));
                }
            }
        }
        Layer {
            width: bm.width,
            height: bm.height,
            targets,
            factories: vec![],
            obstacles: vec![],
            starts: vec![],
            is_map: false,
        }
    }

    fn from_cells(cells: Vec<(i64, i64)>) -> Layer {
        let x0 = cells.iter().map(|c| c.0).min().unwrap_or(0);
        let y0 = cells.iter().map(|c| c.1).min().unwrap_or(0);
        let x1 = cells.iter().map(|c| c.0).max().unwrap_or(-1);
        let y1 = cells.iter().map(|c| c.1).max().unwrap_or(-1);
        let targets = cells
            .iter()
            .map(|&(x, y)| ((x - x0) as u32, (y - y0) as u32))
            .collect();
        Layer {
            width: (x1 - x0 + 1).max(0) as u32,
            height: (y1 - y0 + 1).max(0) as u32,
            targets,
            factories: vec![],
            obstacles: vec![],
            starts: vec![],
            is_map: false,
        }
    }

    fn from_map(file: &str, text: &str, map: &Spanned<String>) -> Result<Layer, InputError> {
        // Find where the string's content starts in the file, so errors point into the map.
        let span = map.span();
        let raw = &text[span.clone()];
        let mut content_start = span.start;
        for q in ["\"\"\"", "'''"] {
            if raw.starts_with(q) {
                content_start += 3;
                if text[content_start..].starts_with("\r\n") {
                    content_start += 2;
                } else if text[content_start..].starts_with('\n') {
                    content_start += 1;
                }
                break;
            }
        }
        if content_start == span.start {
            content_start += 1; // a one-line "..." string
        }
        let (line0, col0) = line_col(text, content_start);
        let rows: Vec<&str> = map
            .get_ref()
            .lines()
            .map(|l| l.trim_end())
            .filter(|l| !l.is_empty())
            .collect();
        let first_row = map
            .get_ref()
            .lines()
            .position(|l| !l.trim_end().is_empty())
            .unwrap_or(0);
        let width = rows.iter().map(|r| r.chars().count()).max().unwrap_or(0) as u32;
        let mut layer = Layer {
            width,
            height: rows.len() as u32,
            targets: vec![],
            factories: vec![],
            obstacles: vec![],
            starts: vec![],
            is_map: true,
        };
        for (y, row) in rows.iter().enumerate() {
            let n = row.chars().count() as u32;
            let line = line0 + first_row + y;
            let col_base = if first_row + y == 0 { col0 } else { 1 };
            if n != width {
                return Err(InputError::at(
                    file,
                    line,
                    col_base + n as usize,
                    format!(
                        "map row {} has {} cells, the widest has {}",
                        y + 1,
                        n,
                        width
                    ),
                ));
            }
            for (x, ch) in row.chars().enumerate() {
                let xy = (x as u32, y as u32);
                match ch {
                    '#' => layer.targets.push(xy),
                    'F' => layer.factories.push(xy),
                    'X' => layer.obstacles.push(xy),
                    'B' => layer.starts.push(xy),
                    '.' => {}
                    other => {
                        return Err(InputError::at(
                            file,
                            line,
                            col_base + x,
                            format!(
                                "unknown map character {other:?}: expected '#' target, 'F' factory, 'X' obstacle, 'B' bot or '.' free"
                            ),
                        ));
                    }
                }
            }
        }
        Ok(layer)
    }
}

type Span = Option<std::ops::Range<usize>>;

fn positive(
    v: &Option<Spanned<i64>>,
    what: &str,
    min: i64,
    max: i64,
) -> Result<Option<i64>, (Span, String)> {
    match v {
        None => Ok(None),
        Some(s) if *s.get_ref() < min => Err((
            Some(s.span()),
            format!("{what} must be at least {min}, got {}", s.get_ref()),
        )),
        Some(s) if *s.get_ref() > max => Err((
            Some(s.span()),
            format!("{what} must be at most {max}, got {}", s.get_ref()),
        )),
        Some(s) => Ok(Some(*s.get_ref())),
    }
}

fn build(name: String, raw: RawScenario, layer: Layer) -> Result<Scenario, (Span, String)> {
    if layer.targets.is_empty() {
        let span = raw.shape.as_ref().map(|s| s.span());
        return Err((span, "the shape has no target cells".into()));
    }
    let margin_default = if layer.is_map {
        0
    } else {
        i64::from(DEFAULT_MARGIN)
    };
    let margin = positive(&raw.margin, "margin", 0, 1 << 16)?.unwrap_or(margin_default) as u32;
    let width =
        positive(&raw.width, "width", 1, 1 << 16)?.map_or(layer.width + 2 * margin, |w| w as u32);
    let height = positive(&raw.height, "height", 1, 1 << 16)?
        .map_or(layer.height + 2 * margin, |h| h as u32);
    if u64::from(width) * u64::from(height) > MAX_CELLS {
        return Err((
            None,
            format!("grid {width}x{height} is larger than {MAX_CELLS} cells"),
        ));
    }
    if layer.width + margin > width || layer.height + margin > height {
        let span = raw.width.as_ref().or(raw.height.as_ref()).map(|s| s.span());
        return Err((
            span,
            format!(
                "the shape ({}x{} at margin {margin}) is off the {width}x{height} grid",
                layer.width, layer.height
            ),
        ));
    }
    let n = (width * height) as usize;
    let mut terrain = vec![Terrain::Free; n];
    let at = |x: u32, y: u32| ((y + margin) * width + x + margin) as usize;
    for &(x, y) in &layer.targets {
        terrain[at(x, y)] = Terrain::Target;
    }
    for &(x, y) in &layer.obstacles {
        terrain[at(x, y)] = Terrain::Obstacle;
    }
    let in_grid =
        |p: &Xy| p[0] >= 0 && p[1] >= 0 && p[0] < i64::from(width) && p[1] < i64::from(height);
    let cell = |p: &Xy| (p[1] as u32 * width + p[0] as u32) as usize;
    if let Some(obs) = &raw.obstacles {
        for p in obs.get_ref() {
            if !in_grid(p) {
                return Err((
                    Some(obs.span()),
                    format!(
                        "obstacle ({},{}) is off the {width}x{height} grid",
                        p[0], p[1]
                    ),
                ));
            }
            if terrain[cell(p)] == Terrain::Target {
                return Err((
                    Some(obs.span()),
                    format!("obstacle ({},{}) is on the target", p[0], p[1]),
                ));
            }
            terrain[cell(p)] = Terrain::Obstacle;
        }
    }
    let factories: Vec<usize> = if let Some(fs) = &raw.factories {
        let mut v = Vec::new();
        for p in fs.get_ref() {
            if !in_grid(p) {
                return Err((
                    Some(fs.span()),
                    format!(
                        "factory ({},{}) is off the {width}x{height} grid",
                        p[0], p[1]
                    ),
                ));
            }
            v.push(cell(p));
        }
        if v.is_empty() {
            return Err((
                Some(fs.span()),
                "a scenario needs at least one factory".into(),
            ));
        }
        v.extend(layer.factories.iter().map(|&(x, y)| at(x, y)));
        v
    } else if !layer.factories.is_empty() {
        layer.factories.iter().map(|&(x, y)| at(x, y)).collect()
    } else {
        let (w, h) = (width as usize, height as usize);
        let mut c = vec![0, w - 1, (h - 1) * w, h * w - 1];
        c.dedup();
        c.sort_unstable();
        c.dedup();
        c
    };
    let fspan = raw.factories.as_ref().map(|s| s.span());
    for &f in &factories {
        let p = Pos::new(f as u32 % width, f as u32 / width);
        match terrain[f] {
            Terrain::Target => return Err((fspan, format!("factory {p} is on the target"))),
            Terrain::Obstacle => return Err((fspan, format!("factory {p} is on an obstacle"))),
            _ => terrain[f] = Terrain::Factory,
        }
    }
    let arena = Arena::new(width, height, terrain);
    let radius = positive(&raw.radius, "radius", 1, i64::from(MAX_RADIUS))?
        .map_or(DEFAULT_RADIUS, |r| r as u32);
    let mut given: Vec<CellId> = Vec::new();
    let sspan = raw.starts.as_ref().map(|s| s.span());
    let explicit = raw
        .starts
        .as_ref()
        .map(|s| s.get_ref().clone())
        .unwrap_or_default();
    for p in &explicit {
        if !in_grid(p) {
            return Err((
                sspan,
                format!(
                    "bot start ({},{}) is off the {width}x{height} grid",
                    p[0], p[1]
                ),
            ));
        }
        given.push(cell(p) as CellId);
    }
    given.extend(layer.starts.iter().map(|&(x, y)| at(x, y) as CellId));
    for (i, &c) in given.iter().enumerate() {
        let p = arena.pos(c);
        if !arena.is_open(c) {
            return Err((sspan, format!("bot start {p} is not a free or target cell")));
        }
        if given[..i].contains(&c) {
            return Err((sspan, format!("two bots start on {p}")));
        }
    }
    let bots = match positive(&raw.bots, "bots", 0, i64::from(MAX_BOTS))? {
        Some(0) => {
            return Err((
                raw.bots.as_ref().map(|s| s.span()),
                "bots must be at least 1".into(),
            ));
        }
        Some(b) => b as u32,
        None if !given.is_empty() => given.len() as u32,
        None => DEFAULT_BOTS,
    };
    given.truncate(bots as usize);
    let starts = default_starts(&arena, &given, bots)
        .map_err(|m| (raw.bots.as_ref().map(|s| s.span()), m))?;
    let max_ticks = positive(&raw.max_ticks, "max_ticks", 1, i64::MAX)?
        .map_or_else(|| Scenario::default_max_ticks(&arena), |t| t as u64);
    let mut bounds = Bounds::derive(width, height);
    if let Some(d) = positive(&raw.deadlock_ticks, "deadlock_ticks", 1, i64::MAX)? {
        bounds.deadlock_ticks = d as u64;
    }
    if let Some(l) = positive(&raw.livelock_ticks, "livelock_ticks", 1, i64::MAX)? {
        bounds.livelock_ticks = l as u64;
    }
    if let Some(c) = positive(&raw.cycle_ticks, "cycle_ticks", 1, i64::MAX)? {
        bounds.cycle_ticks = c as u64;
    }
    let starts = starts.into_iter().map(|c| arena.pos(c)).collect();
    let controller = match &raw.controller {
        Some(c) if c.get_ref().trim().is_empty() => {
            return Err((Some(c.span()), "controller must not be empty".into()));
        }
        Some(c) => Some(c.get_ref().trim().to_string()),
        None => None,
    };
    let s = Scenario {
        name,
        arena,
        starts,
        radius,
        max_ticks,
        bounds,
        controller,
    };
    s.check_buildable().map_err(|m| (None, m))?;
    Ok(s)
}

/// Completes `given` to `n` bot starts. New bots go round the factories in order (bot `i`
/// next to factory `i mod F`), each to the free non-target cell nearest that factory
/// (Manhattan distance, ties by y then x) not yet taken. Target cells are never chosen, so
/// no bot starts where a block must go.
pub fn default_starts(arena: &Arena, given: &[CellId], n: u32) -> Result<Vec<CellId>, String> {
    let mut taken: Vec<bool> = vec![false; arena.len() as usize];
    for &c in given {
        taken[c as usize] = true;
    }
    let mut out = given.to_vec();
    let facs = arena.factories();
    if facs.is_empty() {
        return Err("the scenario has no factory".into());
    }
    // Each factory's free cells in order of (distance, cell), produced a diamond ring at a
    // time and only as far as the bots need: sorting every free cell for every factory
    // cost seconds on the largest grids.
    let mut rings: Vec<Ring> = facs.iter().map(|&f| Ring::new(arena, f)).collect();
    let mut k = 0usize;
    while out.len() < n as usize {
        let f = k % facs.len();
        k += 1;
        match rings[f].next_untaken(arena, &taken) {
            Some(c) => {
                taken[c as usize] = true;
                out.push(c);
            }
            None => {
                let free = (0..arena.len())
                    .filter(|&c| arena.terrain(c) == Terrain::Free)
                    .count();
                return Err(format!(
                    "no room for {n} bots: only {free} free cells off the target"
                ));
            }
        }
    }
    Ok(out)
}

/// The free cells round one factory, nearest first (Manhattan distance, then cell id),
/// one ring of equal distance at a time.
struct Ring {
    centre: Pos,
    /// The distance of the ring in `cells`.
    d: u32,
    cells: Vec<CellId>,
    next: usize,
}

impl Ring {
    fn new(arena: &Arena, f: CellId) -> Ring {
        // Distance 0 is the factory itself, never a free cell.
        Ring {
            centre: arena.pos(f),
            d: 0,
            cells: Vec::new(),
            next: 0,
        }
    }

    /// The nearest free cell not `taken`, or `None` when every one is. It stays next until
    /// the caller marks it taken.
    fn next_untaken(&mut self, arena: &Arena, taken: &[bool]) -> Option<CellId> {
        let far = arena.width() + arena.height();
        loop {
            while let Some(&c) = self.cells.get(self.next) {
                if !taken[c as usize] {
                    return Some(c);
                }
                self.next += 1;
            }
            if self.d >= far {
                return None;
            }
            self.d += 1;
            self.fill(arena);
        }
    }

    /// The free cells at distance `d` from the centre, in cell order.
    fn fill(&mut self, arena: &Arena) {
        self.cells.clear();
        self.next = 0;
        let (cx, cy, d) = (
            i64::from(self.centre.x),
            i64::from(self.centre.y),
            i64::from(self.d),
        );
        let (w, h) = (i64::from(arena.width()), i64::from(arena.height()));
        for y in (cy - d).max(0)..=(cy + d).min(h - 1) {
            let r = d - (y - cy).abs();
            let xs = if r == 0 {
                &[cx][..]
            } else {
                &[cx - r, cx + r][..]
            };
            for &x in xs {
                if (0..w).contains(&x) {
                    let c = arena.id(Pos::new(x as u32, y as u32));
                    if arena.terrain(c) == Terrain::Free {
                        self.cells.push(c);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first form of [`default_starts`]: every free cell sorted for every factory.
    fn default_starts_reference(arena: &Arena, given: &[CellId], n: u32) -> Option<Vec<CellId>> {
        let mut taken: Vec<bool> = vec![false; arena.len() as usize];
        for &c in given {
            taken[c as usize] = true;
        }
        let mut out = given.to_vec();
        let facs = arena.factories();
        let free: Vec<CellId> = (0..arena.len())
            .filter(|&c| arena.terrain(c) == Terrain::Free)
            .collect();
        let lists: Vec<Vec<CellId>> = facs
            .iter()
            .map(|&fc| {
                let mut l = free.clone();
                l.sort_by_key(|&c| (arena.manhattan(fc, c), c));
                l
            })
            .collect();
        let mut cursor = vec![0usize; facs.len()];
        let mut k = 0usize;
        while out.len() < n as usize {
            let f = k % facs.len();
            k += 1;
            let list = &lists[f];
            while cursor[f] < list.len() && taken[list[cursor[f]] as usize] {
                cursor[f] += 1;
            }
            let &c = list.get(cursor[f])?;
            taken[c as usize] = true;
            out.push(c);
        }
        Some(out)
    }

    #[test]
    fn default_starts_match_the_full_sort() {
        let mut rng = crate::schedule::rng::Rng::new(7);
        for case in 0..400 {
            let (w, h) = (1 + rng.below(14) as u32, 1 + rng.below(14) as u32);
            let terrain: Vec<Terrain> = (0..w * h)
                .map(|_| match rng.below(10) {
                    0 => Terrain::Obstacle,
                    1 => Terrain::Target,
                    2 if rng.below(3) == 0 => Terrain::Factory,
                    _ => Terrain::Free,
                })
                .collect();
            let arena = Arena::new(w, h, terrain);
            if arena.factories().is_empty() {
                continue;
            }
            let frees: Vec<CellId> = (0..arena.len())
                .filter(|&c| arena.terrain(c) == Terrain::Free)
                .collect();
            let given: Vec<CellId> = frees
                .iter()
                .copied()
                .filter(|_| rng.below(8) == 0)
                .collect();
            for n in [
                given.len() as u32,
                given.len() as u32 + 1,
                frees.len() as u32,
                frees.len() as u32 + 1,
            ] {
                let ours = default_starts(&arena, &given, n).ok();
                let reference = default_starts_reference(&arena, &given, n);
                assert_eq!(ours, reference, "case {case}, {w}x{h}, {n} bots");
            }
        }
    }

    fn load(text: &str) -> Result<Scenario, InputError> {
        Scenario::from_toml("t.toml", text, Path::new("."), "t".into())
    }

    #[test]
    fn ascii_map_defines_the_whole_world() {
        let s = load("[shape]\nmap = \"\"\"\nF...\n.##.\n.##B\n\"\"\"\n").unwrap();
        assert_eq!((s.arena.width(), s.arena.height()), (4, 3));
        assert_eq!(s.arena.factories(), &[0]);
        assert_eq!(s.arena.targets().len(), 4);
        assert_eq!(s.starts, vec![Pos::new(3, 2)]);
    }

    #[test]
    fn defaults_give_corner_factories_and_four_bots() {
        let s = load("[shape]\npolygon = [[0,0],[4,0],[4,4],[0,4]]\n").unwrap();
        assert_eq!((s.arena.width(), s.arena.height()), (10, 10));
        assert_eq!(s.arena.factories(), &[0, 9, 90, 99]);
        assert_eq!(s.starts.len(), 4);
        assert_eq!(s.starts[0], Pos::new(1, 0));
        assert!(s.starts.iter().all(|&p| !s.arena.is_target(s.arena.id(p))));
    }

    #[test]
    fn errors_point_at_the_key() {
        let e = load("radius = 0\n[shape]\npolygon = [[0,0],[4,0],[4,4]]\n").unwrap_err();
        assert_eq!(e.at, Some((1, 10)));
        assert!(e.msg.contains("radius"));
        let e = load("[shape]\nmap = \"\"\"\n..\n.?\n\"\"\"\n").unwrap_err();
        assert_eq!(e.at, Some((4, 2)), "{e}");
    }
}
