//! Media by name, and liquids from table files.
//!
//! Built-in names: `"Air"`, `"CombustionGas"` (air + lean C12H23 products, takes `far`), `"JP8"`
//! (alias `"Jet-A"`), `"PAO"` (default PAO data, alias `"PAO-CoolProp"`), `"PAO-Sleiti"`,
//! `"Oil-23699"`, `"Hydraulic-83282"`. Look-up is exact first, then case-insensitive.
//!
//! # Table files
//!
//! [`register_table_file`] adds a liquid without Rust code. Columns are T (K), rho (kg/m³),
//! cp (J/(kg·K)), mu (Pa·s), k (W/(m·K)); T must increase strictly and every value must be
//! positive and finite. At least two rows.
//!
//! CSV (`.csv`): `#` starts a comment; `# name: X` and `# source: Y` comments set the name and
//! source; the first other line is the header naming the five columns in any order.
//!
//! ```text
//! # name: Coolant-X
//! # source: vendor data sheet
//! T,rho,cp,mu,k
//! 250,850,1900,0.02,0.14
//! 300,815,2050,0.006,0.135
//! ```
//!
//! RON (`.ron`): `(name: "Coolant-X", source: "...", rows: [(250.0, 850.0, 1900.0, 0.02, 0.14), ...])`
//! with `name` and `source` optional and each row `(T, rho, cp, mu, k)`.
//!
//! Without a `name` the file stem is used. Tables use monotone cubic interpolation (viscosity in
//! ln μ), linear extension outside, and their T range as the valid range.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, OnceLock, RwLock};

use serde::Deserialize;

use crate::error::MediaError;
use t2t_expr::ExternalFunction;

use crate::gas::{Gas, GasProp};
use crate::liquid::LiquidProp;
use crate::liquid::{self, Curve, Liquid, Pchip, Viscosity};

/// Whether a medium is a gas or a liquid (connected ports must share the medium).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MediumKind {
    /// Ideal gas (compressible).
    Gas,
    /// Incompressible liquid.
    Liquid,
}

/// A registered medium.
#[derive(Clone, Debug)]
pub enum Medium {
    /// An ideal-gas medium.
    Gas(Gas),
    /// A liquid medium.
    Liquid(Arc<Liquid>),
}

impl Medium {
    /// The registry name.
    pub fn name(&self) -> &str {
        match self {
            Medium::Gas(g) => g.name(),
            Medium::Liquid(l) => &l.name,
        }
    }
    /// Gas or liquid.
    pub fn kind(&self) -> MediumKind {
        match self {
            Medium::Gas(_) => MediumKind::Gas,
            Medium::Liquid(_) => MediumKind::Liquid,
        }
    }
    /// The gas, if this is one.
    pub fn as_gas(&self) -> Option<&Gas> {
        match self {
            Medium::Gas(g) => Some(g),
            Medium::Liquid(_) => None,
        }
    }
    /// The liquid, if this is one.
    pub fn as_liquid(&self) -> Option<&Arc<Liquid>> {
        match self {
            Medium::Liquid(l) => Some(l),
            Medium::Gas(_) => None,
        }
    }
    /// Whether two ports with these media may be connected (same medium).
    pub fn same_as(&self, other: &Medium) -> bool {
        self.name() == other.name()
    }

    /// Property names accepted by [`Medium::function`].
    pub fn property_names(&self) -> &'static [&'static str] {
        match self {
            Medium::Gas(_) => &GAS_PROPS,
            Medium::Liquid(_) => &LIQUID_PROPS,
        }
    }

    /// A property of this medium as an [`ExternalFunction`] with exact partials, by name.
    /// Gases: `cp, h, s0, gamma, mu, k` of `(T[, far])`, `s, rho` of `(T, p[, far])`, `R` of
    /// `([far])`, `T_of_h` of `(h[, far])`, `T_of_s_p` of `(s, p[, far])` (`far` only for
    /// `CombustionGas`). Liquids: `rho, cp, h, mu, nu, k, Pr` of `(T)`.
    /// Returns the argument names alongside.
    pub fn function(
        &self,
        property: &str,
    ) -> Result<(Arc<dyn ExternalFunction>, Vec<&'static str>), MediaError> {
        let unknown = || MediaError::InvalidInput {
            what: self.name().to_string(),
            message: format!(
                "unknown property `{property}`; known: {}",
                self.property_names().join(", ")
            ),
        };
        match self {
            Medium::Gas(g) => {
                let p = match property {
                    "cp" => GasProp::Cp,
                    "h" => GasProp::H,
                    "s0" => GasProp::S0,
                    "s" => GasProp::S,
                    "gamma" => GasProp::Gamma,
                    "R" => GasProp::R,
                    "rho" => GasProp::Rho,
                    "T_of_h" => GasProp::TFromH,
                    "T_of_s_p" => GasProp::TFromS,
                    "mu" => GasProp::Mu,
                    "k" => GasProp::K,
                    _ => return Err(unknown()),
                };
                Ok((g.function(p), p.arg_names(g.has_far())))
            }
            Medium::Liquid(l) => {
                let p = match property {
                    "rho" => LiquidProp::Rho,
                    "cp" => LiquidProp::Cp,
                    "h" => LiquidProp::H,
                    "mu" => LiquidProp::Mu,
                    "nu" => LiquidProp::Nu,
                    "k" => LiquidProp::K,
                    "Pr" => LiquidProp::Pr,
                    _ => return Err(unknown()),
                };
                Ok((l.function(p), vec!["T"]))
            }
        }
    }
}

const GAS_PROPS: [&str; 11] = [
    "cp", "h", "s0", "s", "gamma", "R", "rho", "T_of_h", "T_of_s_p", "mu", "k",
];
const LIQUID_PROPS: [&str; 7] = ["rho", "cp", "h", "mu", "nu", "k", "Pr"];

struct Registry {
    media: BTreeMap<String, Medium>,
    aliases: BTreeMap<String, String>,
    builtin: Vec<String>,
}

fn registry() -> &'static RwLock<Registry> {
    static REG: OnceLock<RwLock<Registry>> = OnceLock::new();
    REG.get_or_init(|| {
        let mut media = BTreeMap::new();
        let mut add = |m: Medium| {
            media.insert(m.name().to_string(), m);
        };
        add(Medium::Gas(Gas::air()));
        add(Medium::Gas(Gas::combustion(12.0, 23.0)));
        for l in [
            liquid::jp8(),
            liquid::pao_coolprop(),
            liquid::pao_sleiti(),
            liquid::oil_23699(),
            liquid::hydraulic_83282(),
        ] {
            add(Medium::Liquid(Arc::new(l)));
        }
        let builtin = media.keys().cloned().collect();
        let mut aliases = BTreeMap::new();
        aliases.insert("Jet-A".to_string(), "JP8".to_string());
        aliases.insert("PAO-CoolProp".to_string(), "PAO".to_string());
        RwLock::new(Registry {
            media,
            aliases,
            builtin,
        })
    })
}

/// The medium registered as `name` (exact, alias, then case-insensitive match).
pub fn medium(name: &str) -> Result<Medium, MediaError> {
    let reg = registry().read().unwrap_or_else(|e| e.into_inner());
    if let Some(m) = reg.media.get(name) {
        return Ok(m.clone());
    }
    if let Some(target) = reg.aliases.get(name) {
        if let Some(m) = reg.media.get(target) {
            return Ok(m.clone());
        }
    }
    let lower = name.to_lowercase();
    let hits: Vec<&Medium> = reg
        .media
        .iter()
        .filter(|(k, _)| k.to_lowercase() == lower)
        .map(|(_, m)| m)
        .chain(
            reg.aliases
                .iter()
                .filter(|(k, _)| k.to_lowercase() == lower)
                .filter_map(|(_, t)| reg.media.get(t)),
        )
        .collect();
    if let Some(m) = hits.first() {
        return Ok((*m).clone());
    }
    Err(MediaError::UnknownMedium {
        name: name.to_string(),
        known: reg
            .media
            .keys()
            .chain(reg.aliases.keys())
            .cloned()
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// Names of all registered media (without aliases), sorted.
pub fn medium_names() -> Vec<String> {
    let reg = registry().read().unwrap_or_else(|e| e.into_inner());
    reg.media.keys().cloned().collect()
}

/// Registers a liquid under its name. Built-in names cannot be replaced; a previously registered
/// user medium of the same name is replaced.
pub fn register_liquid(liq: Liquid) -> Result<Medium, MediaError> {
    liq.validate()?;
    let mut reg = registry().write().unwrap_or_else(|e| e.into_inner());
    if reg.builtin.contains(&liq.name) || reg.aliases.contains_key(&liq.name) {
        return Err(MediaError::InvalidInput {
            what: liq.name.clone(),
            message: "this name belongs to a built-in medium".into(),
        });
    }
    let m = Medium::Liquid(Arc::new(liq));
    reg.media.insert(m.name().to_string(), m.clone());
    Ok(m)
}

/// Loads a liquid table file (CSV or RON, by extension; see the module docs) and registers it.
pub fn register_table_file(path: impl AsRef<Path>) -> Result<Medium, MediaError> {
    let liq = load_table_file(path.as_ref())?;
    register_liquid(liq).map_err(|e| match e {
        MediaError::InvalidInput { message, .. } => MediaError::Table {
            path: path.as_ref().display().to_string(),
            message,
        },
        other => other,
    })
}

#[derive(Deserialize)]
struct RonTable {
    #[serde(default)]
    name: String,
    #[serde(default)]
    source: String,
    rows: Vec<(f64, f64, f64, f64, f64)>,
}

const COLS: [&str; 5] = ["T", "rho", "cp", "mu", "k"];

/// Loads a liquid table file without registering it.
pub fn load_table_file(path: &Path) -> Result<Liquid, MediaError> {
    let p = path.display().to_string();
    let err = |message: String| MediaError::Table {
        path: p.clone(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read file: {e}")))?;
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("table")
        .to_string();
    let ext = path
        .extension()
        .and_then(|s| s.to_str())
        .unwrap_or("")
        .to_lowercase();
    let (name, source, rows) = if ext == "ron" {
        let t: RonTable = ron::from_str(&text).map_err(|e| {
            err(format!(
                "RON parse error at line {}, column {}: {}",
                e.span.start.line, e.span.start.col, e.code
            ))
        })?;
        (
            Some(t.name).filter(|n| !n.is_empty()),
            Some(t.source).filter(|s| !s.is_empty()),
            t.rows
                .into_iter()
                .map(|r| [r.0, r.1, r.2, r.3, r.4])
                .collect(),
        )
    } else if ext == "csv" {
        parse_csv(&text).map_err(err)?
    } else {
        return Err(err(format!(
            "unknown table format `.{ext}` (use .csv or .ron)"
        )));
    };
    table_liquid(
        name.unwrap_or(stem),
        source.unwrap_or_else(|| format!("table file {p}")),
        &rows,
    )
    .map_err(err)
}

type Parsed = (Option<String>, Option<String>, Vec<[f64; 5]>);

fn parse_csv(text: &str) -> Result<Parsed, String> {
    let mut name = None;
    let mut source = None;
    let mut order: Option<[usize; 5]> = None;
    let mut rows = Vec::new();
    for (ln, raw) in text.lines().enumerate() {
        let line = raw.trim();
        let lineno = ln + 1;
        if line.is_empty() {
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            let c = c.trim();
            if let Some(v) = c.strip_prefix("name:") {
                name = Some(v.trim().to_string());
            } else if let Some(v) = c.strip_prefix("source:") {
                source = Some(v.trim().to_string());
            }
            continue;
        }
        let cells: Vec<&str> = line.split([',', ';', '\t']).map(str::trim).collect();
        match order {
            None => {
                let mut o = [usize::MAX; 5];
                for (j, col) in COLS.iter().enumerate() {
                    let found: Vec<usize> = cells
                        .iter()
                        .enumerate()
                        .filter(|(_, c)| c.eq_ignore_ascii_case(col))
                        .map(|(i, _)| i)
                        .collect();
                    match found.as_slice() {
                        [i] => o[j] = *i,
                        [] => {
                            return Err(format!(
                                "line {lineno}: header lacks column `{col}` (need T, rho, cp, mu, k; found {})",
                                cells.join(", ")
                            ))
                        }
                        _ => return Err(format!("line {lineno}: header names column `{col}` twice")),
                    }
                }
                order = Some(o);
            }
            Some(o) => {
                let row_no = rows.len() + 1;
                let mut r = [0.0; 5];
                for (j, &ci) in o.iter().enumerate() {
                    let cell = cells.get(ci).ok_or_else(|| {
                        format!("row {row_no} (line {lineno}): missing column `{}`", COLS[j])
                    })?;
                    r[j] = cell.parse::<f64>().map_err(|_| {
                        format!(
                            "row {row_no} (line {lineno}), column `{}`: cannot parse `{cell}` as a number",
                            COLS[j]
                        )
                    })?;
                }
                rows.push(r);
            }
        }
    }
    if order.is_none() {
        return Err("no header line (need columns T, rho, cp, mu, k)".into());
    }
    Ok((name, source, rows))
}

fn table_liquid(name: String, source: String, rows: &[[f64; 5]]) -> Result<Liquid, String> {
    if rows.len() < 2 {
        return Err(format!("need at least two data rows, found {}", rows.len()));
    }
    for (i, r) in rows.iter().enumerate() {
        for (j, v) in r.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0) {
                return Err(format!(
                    "row {}, column `{}`: value {v} must be positive and finite",
                    i + 1,
                    COLS[j]
                ));
            }
        }
        if i > 0 && r[0] <= rows[i - 1][0] {
            return Err(format!(
                "row {}, column `T`: {} is not greater than the previous row's {} (T must increase strictly)",
                i + 1,
                r[0],
                rows[i - 1][0]
            ));
        }
    }
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let col = |j: usize, log: bool| -> Result<Pchip, String> {
        Pchip::new(
            t.clone(),
            rows.iter()
                .map(|r| if log { r[j].ln() } else { r[j] })
                .collect(),
        )
    };
    Ok(Liquid {
        name,
        source,
        t_min: t[0],
        t_max: t[t.len() - 1],
        rho: Curve::Pchip(col(1, false)?),
        cp: Curve::Pchip(col(2, false)?),
        mu: Viscosity::Dynamic(Curve::LogPchip(col(3, true)?)),
        k: Curve::Pchip(col(4, false)?),
    })
}
