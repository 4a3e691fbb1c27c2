//! `verify --explore FILE`: the explored state graph as one self-contained HTML page, to
//! browse state by state: each state's grid, depth and outcome, its successors with the
//! decisions that lead there, its parent, and a jump to the first failure. The graph is
//! recorded only when asked for (it holds a picture of every state), so use it on tiny
//! worlds.

use super::model::{Decision, Node, outcome_class};
use crate::engine::Status;
use crate::world::Terrain;
use serde_json::json;

/// The recorded graph: a picture per state (by index) and every transition booked.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    /// Per state: its picture (grid rows, then one line per bot).
    pub pictures: Vec<String>,
    /// Per state: its outcome class, if terminal.
    pub outcomes: Vec<Option<String>>,
    /// (from, to, decision label), in booking order.
    pub edges: Vec<(u32, u32, String)>,
}

/// A decision as one line: `faults 1:crash; order 1,0`.
pub fn decision_label(d: &Decision) -> String {
    let order: Vec<String> = d.order.iter().map(|b| b.to_string()).collect();
    let mut s = String::new();
    if !d.faults.is_empty() {
        let f: Vec<String> = d
            .faults
            .iter()
            .map(|(b, k)| format!("{b}:{}", k.name()))
            .collect();
        s.push_str(&format!("faults {}; ", f.join(",")));
    }
    s.push_str(&format!("order [{}]", order.join(",")));
    s
}

/// A state's picture: `F` factory, `%` obstacle, `o` empty target cell, `#` block, `.`
/// free, a digit for a bot (its id mod 10); then a line per bot.
pub fn picture<M>(node: &Node<M>) -> String {
    let st = &node.state;
    let a = &st.world.arena;
    let mut rows: Vec<Vec<char>> = (0..a.height())
        .map(|y| {
            (0..a.width())
                .map(|x| {
                    let c = a.id(crate::world::Pos { x, y });
                    if st.world.has_block(c) {
                        '#'
                    } else {
                        match a.terrain(c) {
                            Terrain::Factory => 'F',
                            Terrain::Target => 'o',
                            Terrain::Free => '.',
                            Terrain::Obstacle => '%',
                        }
                    }
                })
                .collect()
        })
        .collect();
    let mut lines = Vec::new();
    for (i, b) in st.bots.iter().enumerate() {
        let p = a.pos(b.at);
        if b.status != Status::Removed {
            rows[p.y as usize][p.x as usize] = char::from_digit((i % 10) as u32, 10).unwrap_or('?');
        }
        lines.push(format!(
            "bot {i} at ({}, {}){}, {:?}",
            p.x,
            p.y,
            if b.carrying { ", carrying" } else { "" },
            b.status
        ));
    }
    let mut out: Vec<String> = rows.into_iter().map(|r| r.into_iter().collect()).collect();
    out.extend(lines);
    out.push(format!("faults left {}", node.faults_left));
    out.join("\n")
}

/// The page: the graph as JSON inside a small viewer, no outside resources.
pub fn html(title: &str, graph: &Graph, failure: Option<u32>, depths: &[u32]) -> String {
    let data = json!({
        "title": title,
        "failure": failure,
        "depth": depths,
        "picture": graph.pictures,
        "outcome": graph.outcomes,
        "edges": graph.edges.iter().map(|(a, b, l)| json!([a, b, l])).collect::<Vec<_>>(),
    });
    // `</` cannot end the script early inside JSON strings once escaped.
    let data = data.to_string().replace("</", "<\\/");
    format!(
        r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>verify: {title}</title>
<style>
body {{ font-family: sans-serif; margin: 1em; }}
pre {{ font-size: 18px; line-height: 1.1; background: #f4f4f4; padding: .5em; display: inline-block; }}
button {{ margin: 2px; }}
.fail {{ color: #b00; font-weight: bold; }}
</style></head>
<body>
<h1>verify: <span id="title"></span></h1>
<p><span id="counts"></span> <button id="home">start</button> <button id="tofail">first failure</button>
go to state <input id="go" size="6"></p>
<h2 id="head"></h2>
<pre id="pic"></pre>
<div id="parents"></div>
<h3>Successors</h3>
<div id="succs"></div>
<script id="graph" type="application/json">{data}</script>
<script>
const G = JSON.parse(document.getElementById("graph").textContent);
const out = {{}}, inn = {{}};
G.edges.forEach(([a, b, l]) => {{ (out[a] = out[a] || []).push([b, l]); (inn[b] = inn[b] || []).push([a, l]); }});
document.getElementById("title").textContent = G.title;
document.getElementById("counts").textContent = G.picture.length + " states, " + G.edges.length + " transitions.";
function show(i) {{
  if (!(i >= 0 && i < G.picture.length)) return;
  location.hash = i;
  const o = G.outcome[i];
  const h = document.getElementById("head");
  h.textContent = "state " + i + ", depth " + G.depth[i] + (o ? ", " + o : "") + (i === G.failure ? " (the failure found)" : "");
  h.className = i === G.failure ? "fail" : "";
  document.getElementById("pic").textContent = G.picture[i];
  const link = (j, l) => {{ const b = document.createElement("button"); b.textContent = l + " \u2192 " + j + (G.outcome[j] ? " (" + G.outcome[j] + ")" : ""); b.onclick = () => show(j); return b; }};
  const p = document.getElementById("parents"); p.textContent = "reached from: ";
  (inn[i] || []).slice(0, 50).forEach(([a, l]) => {{ const b = link(a, l); b.textContent = a + " by " + l; p.appendChild(b); }});
  const s = document.getElementById("succs"); s.textContent = "";
  (out[i] || []).forEach(([b, l]) => s.appendChild(link(b, l)));
  if (!(out[i] || []).length) s.textContent = o ? "terminal" : "not expanded (the search stopped first)";
}}
document.getElementById("home").onclick = () => show(0);
document.getElementById("tofail").onclick = () => G.failure !== null && show(G.failure);
document.getElementById("go").onchange = (e) => show(parseInt(e.target.value, 10));
show(parseInt(location.hash.slice(1), 10) || 0);
</script>
</body></html>
"#
    )
}

/// Records state `idx` (new) into the graph.
pub fn record_state<M>(g: &mut Graph, idx: u32, node: &Node<M>) {
    debug_assert_eq!(g.pictures.len(), idx as usize);
    g.pictures.push(picture(node));
    g.outcomes
        .push(node.state.outcome.as_ref().map(outcome_class));
}
