//! The paper's Table I for a fleet: sister tanks side by side against the drawing. A row per
//! spacing — the webframes' Δx1…Δxn, the stringer decks' Δz1…Δzm (top first, as the drawing
//! lists them) and each plate's mean stiffener spacing — and a column per tank, each value with
//! its deviation from the drawing, marked beyond the tolerance. Sister tanks whose counts differ
//! line up by frame number where every tank has its webframes numbered, else by order; a cell a
//! tank has no value for is said as such. Written as CSV, Markdown or a standalone HTML table.

use crate::drawing::{self, DrawingValue};
use crate::report::Report;
use crate::HullSurface;

/// The drawing's values as typed (text, as the page and bundles keep them). A key it does not
/// have is refused: a misspelt one would otherwise be a value silently missing.
#[derive(Clone, Debug, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DrawingText {
    pub webframe_spacing_m: String,
    pub stringer_spacings_m: String,
    pub stiffener_spacing_m: String,
    pub tolerance_m: String,
}

/// The drawing as read: a list of one value applies to every spacing of its kind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drawing {
    pub webframe_m: Vec<f64>,
    pub stringer_m: Vec<f64>,
    pub stiffener_m: Option<f64>,
    pub tolerance_m: f64,
}

/// The tolerance where the drawing gives none, m (the page's default).
pub const DEFAULT_TOLERANCE_M: f64 = 0.01;

impl Drawing {
    /// Reads the values as people write them ([`drawing::read`]); an error names the value.
    pub fn read(text: &DrawingText) -> Result<Drawing, String> {
        let values = |kind, t: &str, name: &str| {
            drawing::read(kind, t)
                .map(|u| u.map(|u| u.values_m).unwrap_or_default())
                .map_err(|e| format!("the drawing's {name}: {e}"))
        };
        let tolerance = values(DrawingValue::Tolerance, &text.tolerance_m, "tolerance_m")?;
        Ok(Drawing {
            webframe_m: values(
                DrawingValue::WebframeSpacing,
                &text.webframe_spacing_m,
                "webframe_spacing_m",
            )?,
            stringer_m: values(
                DrawingValue::StringerSpacings,
                &text.stringer_spacings_m,
                "stringer_spacings_m",
            )?,
            stiffener_m: values(
                DrawingValue::StiffenerSpacing,
                &text.stiffener_spacing_m,
                "stiffener_spacing_m",
            )?
            .first()
            .copied(),
            tolerance_m: tolerance.first().copied().unwrap_or(DEFAULT_TOLERANCE_M),
        })
    }

    /// The table's drawing: the one `given` (typed, or a file), else the first of the tanks'
    /// own (a bundle's, as its sender typed it; one that does not read is none); the default
    /// tolerance where neither says one.
    pub fn chosen<'a>(
        given: Option<&DrawingText>,
        carried: impl IntoIterator<Item = &'a DrawingText>,
    ) -> Result<Drawing, String> {
        let drawing = match given {
            Some(typed) => Drawing::read(typed)?,
            None => (carried.into_iter().next())
                .map(|t| Drawing::read(t).unwrap_or_default())
                .unwrap_or_default(),
        };
        Ok(Drawing {
            tolerance_m: match drawing.tolerance_m > 0.0 {
                true => drawing.tolerance_m,
                false => DEFAULT_TOLERANCE_M,
            },
            ..drawing
        })
    }

    /// The drawing's value for spacing `i` of `n` from `list`: one for all, or one each.
    fn at(list: &[f64], i: usize, n: usize) -> Option<f64> {
        match list.len() {
            1 => Some(list[0]),
            len if len == n => Some(list[i]),
            _ => None,
        }
    }
}

/// A tank of the table: its name (vessel and tank, else its file's) and its report.
pub struct Tank {
    pub name: String,
    pub report: Report,
}

/// What a row measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowKind {
    Webframe,
    StringerDeck,
    Stiffener(HullSurface),
}

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Cell {
    pub value_m: f64,
    /// From the drawing, where it gives this row.
    pub deviation_m: Option<f64>,
    /// Only where the value is not doubted: a doubted one beyond the tolerance is not verified
    /// to be, and says so.
    pub beyond_tolerance: bool,
    /// Measured between members the report doubts (confidence below
    /// [`Confidence::RELIABLE`](crate::confidence::Confidence::RELIABLE)): not to be relied on
    /// without looking.
    pub doubted: bool,
}

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Row {
    /// "Δx1", "Δx Fr. 62–67", "Δz2", "L̄ inner side".
    pub label: String,
    pub kind: RowKind,
    pub drawing_m: Option<f64>,
    /// One per tank, in the table's order: `None` where that tank has no such spacing.
    pub cells: Vec<Option<Cell>>,
}

/// The fleet table.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FleetTable {
    pub tanks: Vec<String>,
    pub rows: Vec<Row>,
    pub tolerance_m: f64,
    /// How the webframe rows line up: "by frame number" or "by order".
    pub aligned_by: &'static str,
}

/// A webframe spacing's key across tanks: its two frames where every tank numbers them, else
/// its place in order.
fn webframe_keys(r: &Report, by_frame: bool) -> Vec<String> {
    (0..r.webframe_spacings.len())
        .map(|i| match by_frame {
            true => format!(
                "{}–{}",
                r.webframes[i].frame_number.as_deref().unwrap_or_default(),
                r.webframes[i + 1]
                    .frame_number
                    .as_deref()
                    .unwrap_or_default()
                    .trim_start_matches("Fr. ")
            ),
            false => format!("{}", i + 1),
        })
        .collect()
}

/// A member the report doubts.
fn doubtful(c: &crate::report::ConfidenceInfo) -> bool {
    c.value < f64::from(crate::confidence::Confidence::RELIABLE)
}

/// A plate's mean stiffener spacing between numbered neighbours (a number skipped spans two
/// spacings, and is no spacing of the drawing's): from the pairs the report relies on where
/// there are any, else from all, doubted.
fn mean_stiffener_spacing(r: &Report, plate: HullSurface) -> Option<(f64, bool)> {
    let on: Vec<_> = r.stiffeners.iter().filter(|s| s.plate == plate).collect();
    let pairs: Vec<(f64, bool)> = (on.windows(2))
        .filter(|w| w[1].number == w[0].number + 1)
        .filter_map(|w| {
            let doubted = doubtful(&w[0].confidence) || doubtful(&w[1].confidence);
            Some((w[0].spacing_to_next_m?, doubted))
        })
        .collect();
    let reliable: Vec<f64> = pairs.iter().filter(|p| !p.1).map(|p| p.0).collect();
    let (used, doubted) = match reliable.is_empty() {
        false => (reliable, false),
        true => (pairs.iter().map(|p| p.0).collect(), true),
    };
    (!used.is_empty()).then(|| (used.iter().sum::<f64>() / used.len() as f64, doubted))
}

impl FleetTable {
    pub fn of(tanks: &[Tank], drawing: &Drawing) -> FleetTable {
        let tol = drawing.tolerance_m;
        let cell = |value_m: f64, drawing_m: Option<f64>, doubted: bool| {
            let deviation_m = drawing_m.map(|d| value_m - d);
            Cell {
                value_m,
                deviation_m,
                beyond_tolerance: !doubted && deviation_m.is_some_and(|d| d.abs() > tol + 1e-9),
                doubted,
            }
        };
        let mut rows = Vec::new();
        // Webframes: by frame number where every tank with webframes numbers them all.
        let by_frame = tanks.iter().all(|t| {
            t.report.webframes.len() < 2
                || t.report.webframes.iter().all(|w| w.frame_number.is_some())
        }) && tanks.iter().any(|t| t.report.frame_numbering.is_some());
        let keys: Vec<Vec<String>> = (tanks.iter())
            .map(|t| webframe_keys(&t.report, by_frame))
            .collect();
        let mut order: Vec<String> = Vec::new();
        for k in keys.iter().flatten() {
            if !order.contains(k) {
                order.push(k.clone());
            }
        }
        if by_frame {
            // Along the ship: by the first frame's number.
            let first = |k: &str| {
                let digits: String = (k.trim_start_matches("Fr. ").chars())
                    .take_while(|c| c.is_ascii_digit() || *c == '-')
                    .collect();
                digits.parse::<i64>().unwrap_or(i64::MAX)
            };
            order.sort_by_key(|k| first(k));
        } else {
            order.sort_by_key(|k| k.parse::<usize>().unwrap_or(usize::MAX));
        }
        let longest = tanks.iter().map(|t| t.report.webframe_spacings.len()).max();
        for (i, key) in order.iter().enumerate() {
            // The drawing's list is along the tank, in order: it names rows by place.
            let drawing_m = Drawing::at(&drawing.webframe_m, i, longest.unwrap_or(0));
            let cells = (tanks.iter().zip(&keys))
                .map(|(t, k)| {
                    let j = k.iter().position(|x| x == key)?;
                    let w = &t.report.webframes;
                    let doubted =
                        (w.get(j).into_iter().chain(w.get(j + 1))).any(|w| doubtful(&w.confidence));
                    Some(cell(t.report.webframe_spacings[j], drawing_m, doubted))
                })
                .collect();
            let label = match by_frame {
                true => format!("Δx {key}"),
                false => format!("Δx{key}"),
            };
            rows.push(Row {
                label,
                kind: RowKind::Webframe,
                drawing_m,
                cells,
            });
        }
        let most = tanks.iter().map(|t| t.report.stringer_spacings.len()).max();
        for i in 0..most.unwrap_or(0) {
            let drawing_m = Drawing::at(&drawing.stringer_m, i, most.unwrap_or(0));
            let cells = (tanks.iter())
                .map(|t| {
                    let v = *t.report.stringer_spacings.get(i)?;
                    let s = &t.report.stringer_decks;
                    let doubted =
                        (s.get(i).into_iter().chain(s.get(i + 1))).any(|s| doubtful(&s.confidence));
                    Some(cell(v, drawing_m, doubted))
                })
                .collect();
            rows.push(Row {
                label: format!("Δz{}", i + 1),
                kind: RowKind::StringerDeck,
                drawing_m,
                cells,
            });
        }
        for plate in HullSurface::ALL {
            let means: Vec<Option<(f64, bool)>> = (tanks.iter())
                .map(|t| mean_stiffener_spacing(&t.report, plate))
                .collect();
            if means.iter().all(Option::is_none) {
                continue;
            }
            let cells = means
                .into_iter()
                .map(|m| m.map(|(v, doubted)| cell(v, drawing.stiffener_m, doubted)))
                .collect();
            rows.push(Row {
                label: format!("L̄ {}", plate.class().name().to_lowercase()),
                kind: RowKind::Stiffener(plate),
                drawing_m: drawing.stiffener_m,
                cells,
            });
        }
        FleetTable {
            tanks: tanks.iter().map(|t| t.name.clone()).collect(),
            rows,
            tolerance_m: tol,
            aligned_by: if by_frame {
                "by frame number"
            } else {
                "by order"
            },
        }
    }

    /// What the table's marks mean, in words (under the Markdown and HTML tables).
    pub fn legend(&self) -> String {
        format!(
            "Spacings in metres, each tank's deviation from the drawing in brackets; * beyond the \
             tolerance of ±{:.3} m. Webframe spacings lined up {}; the stringer decks' top first; \
             L̄ is a plate's mean spacing between numbered neighbouring stiffeners (those the report \
             relies on where there are any). ? : measured between members the report doubts \
             (confidence below 0.5): not verified, whatever its deviation; look before relying on \
             it. — : that tank has no such spacing (fewer members found, or none at that frame).",
            self.tolerance_m, self.aligned_by
        )
    }

    /// CSV: a row per spacing, per tank its value, deviation, whether beyond the tolerance and
    /// whether doubted.
    pub fn csv(&self) -> String {
        let mut head = vec!["spacing".to_string(), "drawing_m".to_string()];
        for t in &self.tanks {
            head.extend([
                format!("{t} m"),
                format!("{t} deviation m"),
                format!("{t} beyond"),
                format!("{t} doubted"),
            ]);
        }
        let mut out = csv_line(&head);
        for row in &self.rows {
            let mut line = vec![row.label.clone(), opt_m(row.drawing_m)];
            for c in &row.cells {
                match c {
                    Some(c) => line.extend([
                        format!("{:.4}", c.value_m),
                        opt_m(c.deviation_m),
                        c.beyond_tolerance.to_string(),
                        c.doubted.to_string(),
                    ]),
                    None => line.extend(["".into(), "".into(), "".into(), "".into()]),
                }
            }
            out += &csv_line(&line);
        }
        out
    }

    /// A cell as the Markdown and HTML tables show it: "4.850 (+0.002)", "4.870 (+0.020)*",
    /// "0.074 (-0.726)?", "—".
    fn shown(c: &Option<Cell>) -> String {
        match c {
            None => "—".into(),
            Some(c) => {
                let dev = c.deviation_m.map(|d| format!(" ({})", signed(d)));
                let mark = match (c.beyond_tolerance, c.doubted) {
                    (true, _) => "*",
                    (false, true) => "?",
                    _ => "",
                };
                format!("{:.3}{}{mark}", c.value_m, dev.unwrap_or_default())
            }
        }
    }

    pub fn markdown(&self) -> String {
        let mut out = format!(
            "| Spacing | Drawing | {} |\n|---|---:|{}\n",
            (self.tanks.iter())
                .map(|t| markdown_text(t))
                .collect::<Vec<_>>()
                .join(" | "),
            "---:|".repeat(self.tanks.len())
        );
        for row in &self.rows {
            let cells: Vec<String> = row.cells.iter().map(Self::shown).collect();
            out += &format!(
                "| {} | {} | {} |\n",
                row.label,
                row.drawing_m.map_or("—".into(), |d| format!("{d:.3}")),
                cells.join(" | ")
            );
        }
        out + "\n" + &self.legend() + "\n"
    }

    /// A standalone HTML page of the table: cells beyond the tolerance in red; each tank's
    /// column headed by its name (`links`: where given, each tank's name links to its report).
    pub fn html(&self, links: &[Option<String>]) -> String {
        let head: String = (self.tanks.iter().enumerate())
            .map(|(k, t)| match links.get(k).cloned().flatten() {
                Some(href) => format!(
                    "<th><a href=\"{}\">{}</a></th>",
                    html_text(&href),
                    html_text(t)
                ),
                None => format!("<th>{}</th>", html_text(t)),
            })
            .collect();
        let mut body = String::new();
        for row in &self.rows {
            body += &format!(
                "<tr><th>{}</th><td>{}</td>",
                html_text(&row.label),
                row.drawing_m.map_or("—".into(), |d| format!("{d:.3}"))
            );
            for c in &row.cells {
                let class = match c {
                    Some(c) if c.beyond_tolerance => " class=\"out\"",
                    Some(c) if c.doubted => " class=\"doubted\"",
                    None => " class=\"none\"",
                    _ => "",
                };
                body += &format!("<td{class}>{}</td>", html_text(&Self::shown(c)));
            }
            body += "</tr>\n";
        }
        format!(
            "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>tankseg fleet \
             table</title>\n<style>body{{font:14px system-ui,sans-serif;margin:16px}}table{{border-collapse:\
             collapse}}th,td{{border:1px solid #bbb;padding:3px 8px;text-align:right;\
             font-variant-numeric:tabular-nums}}th{{background:#f2f2f2}}td.out{{color:#b00000;\
             font-weight:600}}td.doubted{{color:#8a5a00;font-style:italic}}td.none{{color:#888}}</style></head><body>\n<h1>Spacings against the \
             drawing</h1>\n<table>\n<tr><th>Spacing</th><th>Drawing</th>{head}</tr>\n{body}</table>\n<p>{}</p>\n</body></html>\n",
            html_text(&self.legend())
        )
    }
}

fn signed(v: f64) -> String {
    let text = format!("{:.3}", v.abs());
    if text.parse::<f64>() == Ok(0.0) {
        text
    } else if v > 0.0 {
        format!("+{text}")
    } else {
        format!("-{text}")
    }
}

fn opt_m(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:.4}"))
}

/// A CSV line, every cell quoted; text a spreadsheet would run as a formula starts with an
/// apostrophe (a tank's name comes from someone's bundle).
fn csv_line(cells: &[String]) -> String {
    let quoted: Vec<String> = (cells.iter())
        .map(|c| {
            let number = c.trim().parse::<f64>().is_ok();
            let c = if !number && c.starts_with(['=', '+', '-', '@', '\t', '\r']) {
                format!("'{c}")
            } else {
                c.clone()
            };
            format!("\"{}\"", c.replace('"', "\"\""))
        })
        .collect();
    quoted.join(",") + "\n"
}

fn html_text(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A tank's name in a Markdown table: its pipes escaped, on one line.
fn markdown_text(t: &str) -> String {
    t.replace('|', "\\|").replace(['\n', '\r'], " ")
}
