//! The flat model: every variable, parameter and equation of a model with its hierarchy
//! flattened into dotted names (`engine1.hpc.outlet.p`), and the [`Flattener`] that builds it from
//! component instances and connections.

use std::sync::Arc;

use rustc_hash::FxHashMap;
use t2t_domain::{
    BuildError, Builder, Component, Domain, EqOrigin, MediumSpec, ParamValue, Sink, VarAttrs,
    VarKind, VarOverrides,
};
use t2t_expr::{Arena, ExprId, SymId};

use crate::error::CompileError;

/// What a symbol stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum Role {
    /// An unknown of the model.
    Variable,
    /// The time derivative of another symbol.
    Derivative {
        /// The differentiated symbol.
        of: SymId,
    },
    /// A parameter with its value.
    Parameter {
        /// Value.
        value: f64,
    },
}

/// A symbol of the flat model (its name is [`FlatModel::name`]).
#[derive(Clone, Debug)]
pub struct SymInfo {
    /// Meaning.
    pub role: Role,
    /// Attributes (unit, start, nominal...), shared between symbols with equal attributes (every
    /// port variable of a domain, every parameter of a unit): a 1e5-instance model would
    /// otherwise hold millions of copies. Change one with [`Arc::make_mut`].
    pub attrs: Arc<VarAttrs>,
    /// The derivative symbol, once one was created.
    pub der: Option<SymId>,
}

/// The names of all symbols (full netlist paths, `C1.v`, `der(C1.v)`), back to back in one
/// string: a model with millions of symbols would otherwise hold millions of small allocations.
#[derive(Clone, Debug, Default)]
pub struct SymNames {
    text: String,
    /// One past the last byte of each name in `text`; 32 bits (a model with millions of symbols
    /// has far less than 4 GiB of names), half the size of `usize` offsets.
    ends: Vec<u32>,
    /// A copy of one name (see [`SymNames::push_around`]).
    buf: String,
}

impl SymNames {
    /// Number of names.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// Name `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<&str> {
        let end = *self.ends.get(i)? as usize;
        let start = if i == 0 { 0 } else { self.ends[i - 1] as usize };
        Some(&self.text[start..end])
    }

    /// Appends a name made of `parts`.
    fn push(&mut self, parts: &[&str]) {
        for p in parts {
            self.text.push_str(p);
        }
        self.push_end();
    }

    /// Appends `prefix`, name `i` and `suffix` as a new name (`der(x)` from `x`).
    fn push_around(&mut self, prefix: &str, i: usize, suffix: &str) {
        let end = self.ends.get(i).map_or(0, |&e| e as usize);
        let start = if i == 0 { 0 } else { self.ends[i - 1] as usize };
        // The base name goes through a reused buffer: `text` cannot be read while it grows
        // (String::extend_from_within needs a newer Rust than ours), and a copy per name was
        // an allocation per derivative symbol.
        let mut base = std::mem::take(&mut self.buf);
        base.clear();
        base.push_str(&self.text[start..end]);
        self.text.push_str(prefix);
        self.text.push_str(&base);
        self.text.push_str(suffix);
        self.buf = base;
        self.push_end();
    }

    /// Ends the name written last.
    fn push_end(&mut self) {
        let end = u32::try_from(self.text.len()).expect("symbol names beyond 4 GiB");
        self.ends.push(end);
    }

    /// Room for `names` more names of about `bytes_each` bytes.
    fn reserve(&mut self, names: usize, bytes_each: usize) {
        self.ends.reserve(names);
        self.text.reserve(names.saturating_mul(bytes_each));
    }

    /// Every name, in symbol order.
    pub fn iter(&self) -> impl Iterator<Item = &str> + '_ {
        (0..self.len()).filter_map(|i| self.get(i))
    }
}

/// An equation `residual = 0` with its origin.
#[derive(Clone, Debug)]
pub struct FlatEquation {
    /// The residual.
    pub residual: ExprId,
    /// Where it came from.
    pub origin: EqOrigin,
}

/// Most variables a port of any domain has ([`Domain::variables`]; a test checks it).
pub const MAX_PORT_VARS: usize = 4;

/// Up to [`MAX_PORT_VARS`] values stored in place (a port's variables): a model has hundreds of
/// thousands of ports, and two small heap blocks each cost more than the values. Reads as a
/// slice; prints as a list.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct PortVars<T: Copy> {
    values: [T; MAX_PORT_VARS],
    len: u8,
}

impl<T: Copy + Default> PortVars<T> {
    /// `n` copies of `value`.
    ///
    /// # Panics
    /// If `n` exceeds [`MAX_PORT_VARS`] (no domain has that many variables).
    pub fn filled(value: T, n: usize) -> Self {
        assert!(
            n <= MAX_PORT_VARS,
            "a port has at most {MAX_PORT_VARS} variables"
        );
        Self {
            values: [value; MAX_PORT_VARS],
            len: n as u8,
        }
    }
}

impl<T: Copy + Default> FromIterator<T> for PortVars<T> {
    /// # Panics
    /// If the iterator yields more than [`MAX_PORT_VARS`] values.
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        let mut v = Self::filled(T::default(), 0);
        for x in iter {
            assert!(
                (v.len as usize) < MAX_PORT_VARS,
                "a port has at most {MAX_PORT_VARS} variables"
            );
            v.values[v.len as usize] = x;
            v.len += 1;
        }
        v
    }
}

impl<T: Copy> std::ops::Deref for PortVars<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.values[..self.len as usize]
    }
}

impl<T: Copy> std::ops::DerefMut for PortVars<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.values[..self.len as usize]
    }
}

impl<T: Copy + std::fmt::Debug> std::fmt::Debug for PortVars<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// A port of an instance.
#[derive(Clone, Debug)]
pub struct PortInfo {
    /// Full path, e.g. `R1.p`.
    pub path: String,
    /// Domain.
    pub domain: Domain,
    /// Medium name of a fluid port (shared: every port of a medium holds the same text).
    pub medium: Option<Arc<str>>,
    /// Symbols of the domain's variables, in [`Domain::variables`] order.
    pub vars: PortVars<SymId>,
    /// `inStream(...)` placeholder symbols made on request, by variable index; empty for a
    /// domain without stream variables.
    pub in_stream: PortVars<Option<SymId>>,
}

/// One component instance.
#[derive(Clone, Debug)]
pub struct InstanceInfo {
    /// Full path (shared with the origins of the instance's equations).
    pub path: Arc<str>,
    /// Type name (shared by the instances of a type).
    pub type_name: Arc<str>,
}

/// The flat model.
#[derive(Clone, Debug, Default)]
pub struct FlatModel {
    /// Expressions.
    pub arena: Arena,
    /// Symbols, indexed by [`SymId`].
    pub syms: Vec<SymInfo>,
    /// Their names, indexed by [`SymId`] (see [`FlatModel::name`]).
    pub names: SymNames,
    /// Equations ([`crate::compile_flat`] moves them out: empty in a compiled model).
    pub equations: Vec<FlatEquation>,
    /// Initial equations.
    pub initial_equations: Vec<FlatEquation>,
    /// Ports in creation order; an instance's ports are consecutive, in declaration order.
    pub ports: Vec<PortInfo>,
    /// Instances in creation order.
    pub instances: Vec<InstanceInfo>,
    /// Connection sets as given, by port index (see [`Connections`]).
    pub connections: Connections,
    /// Connection equations that are aliases or zeros, in the order they were generated (after
    /// every equation in [`FlatModel::equations`]); alias elimination consumes them.
    pub connection_aliases: Vec<ConnectionAlias>,
    /// The attributes of derivative symbols by the unit and nominal value of the differentiated
    /// symbol: shared like other attributes (one per state would be about 120 bytes each).
    /// Keyed by the address of the unit's text (units are interned, so this is nearly always
    /// one entry per unit and nominal) with the unit kept alive next to the attributes, so that
    /// its address cannot be reused: no string hashed or compared, no reference count touched
    /// on a hit. A fixed table of [`DER_ATTRS_SLOTS`] entries, each key in the slot of its hash
    /// (a newer key replaces an older one): states whose nominal value is their own (a pressure
    /// nominal at its instance's start value) would otherwise fill a map of one entry per state
    /// that no other state ever hits.
    der_attrs: Vec<Option<DerAttrsEntry>>,
    /// The unit of a derivative (`unit/s`, interned) by the address of the unit's text, kept
    /// alive like the keys of `der_attrs`: a state whose nominal value is its own (a pressure
    /// starting at its instance's start value) makes new attributes without formatting a unit.
    der_units: FxHashMap<usize, (Arc<str>, Arc<str>)>,
}

/// A connection equation that is an alias, `a = b` or `a = -b`, or a zero, `a = 0`, kept as data
/// instead of as an expression with a text: alias elimination consumes nearly every one of them
/// directly (a 1e5-component model has about a million), and only one it rejects (a redundant
/// or conflicting connection) becomes an equation, with the same residual and text as if it had
/// been written out (see [`FlatModel::connection_equation`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConnectionAlias {
    /// The left-hand variable.
    pub a: SymId,
    /// The right-hand variable; `None` for `a = 0`.
    pub b: Option<SymId>,
    /// `a = -b` (a two-port flow balance `a + b = 0`) instead of `a = b`.
    pub negate: bool,
    /// What the equation says, for its text.
    pub text: ConnectionText,
}

/// The text of a [`ConnectionAlias`], by ports (indices into [`FlatModel::ports`]) and the index
/// of the port variable in its domain's [`Domain::variables`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConnectionText {
    /// `pa.v = pb.v`
    Across {
        /// First port of the set.
        pa: u32,
        /// The other port.
        pb: u32,
        /// Variable index.
        var: u8,
    },
    /// `pa.v + pb.v = 0`
    Flow {
        /// First port of the set.
        pa: u32,
        /// The other port.
        pb: u32,
        /// Variable index.
        var: u8,
    },
    /// `inStream(port.v) = mix of the other ports` (one other port: its outflow value)
    InStream {
        /// The port.
        port: u32,
        /// Variable index.
        var: u8,
    },
    /// `port.v = 0 (unconnected)`
    UnconnectedFlow {
        /// The port.
        port: u32,
        /// Variable index.
        var: u8,
    },
    /// `inStream(port.v) = port.v (unconnected)`
    UnconnectedStream {
        /// The port.
        port: u32,
        /// Variable index.
        var: u8,
    },
    /// `input.u = output.u`
    Signal {
        /// The input port.
        input: u32,
        /// The output port.
        output: u32,
    },
}

/// Connection sets: which ports each set joins, in the order given, stored as one list of
/// port indices (no per-set allocation, no path strings: a 1e5-node model has about 1e6 ends).
#[derive(Clone, Debug, Default)]
pub struct Connections {
    /// The ends of all sets, concatenated: a port index, or `PATH | i` for `paths[i]`, a path
    /// given as text and not resolved yet.
    ends: Vec<u32>,
    /// One past the last end of each set in `ends`.
    set_ends: Vec<u32>,
    /// Port paths given as text (see [`Flattener::connect`]).
    paths: Vec<String>,
}

/// Tag of an end of [`Connections::ends`] that refers to [`Connections::paths`].
const PATH: u32 = 1 << 31;

/// One end of a connection as handed to the [`Flattener`]: a port by index or by path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum PortRef {
    /// Index in [`FlatModel::ports`].
    Port(u32),
    /// A full port path, looked up when the model is finished.
    Path(String),
}

impl Connections {
    /// The number of sets.
    pub fn len(&self) -> usize {
        self.set_ends.len()
    }

    /// Whether there are no sets.
    pub fn is_empty(&self) -> bool {
        self.set_ends.is_empty()
    }

    /// The sets, each as indices into [`FlatModel::ports`]. In a model returned by
    /// [`Flattener::finish`] every end is a port.
    pub fn iter(&self) -> impl Iterator<Item = &[u32]> + '_ {
        (0..self.set_ends.len()).map(|k| self.raw_set(k))
    }

    /// Set `k` with its ends still tagged (see [`Connections::ends`]).
    fn raw_set(&self, k: usize) -> &[u32] {
        let start = if k == 0 { 0 } else { self.set_ends[k - 1] };
        &self.ends[start as usize..self.set_ends[k] as usize]
    }

    /// Adds a set.
    pub(crate) fn push(&mut self, ends: impl IntoIterator<Item = PortRef>) {
        for e in ends {
            let raw = match e {
                PortRef::Port(i) => i,
                PortRef::Path(p) => {
                    self.paths.push(p);
                    PATH | (self.paths.len() - 1) as u32
                }
            };
            self.ends.push(raw);
        }
        self.set_ends.push(self.ends.len() as u32);
    }

    /// Whether some end is still given by path.
    pub(crate) fn has_paths(&self) -> bool {
        self.ends.iter().any(|&raw| raw & PATH != 0)
    }

    /// Every end of every set, in order: a port index or the unresolved path.
    pub(crate) fn ends(&self) -> impl Iterator<Item = Result<u32, &str>> + '_ {
        self.ends.iter().map(|&raw| self.end(raw))
    }

    fn end(&self, raw: u32) -> Result<u32, &str> {
        if raw & PATH == 0 {
            Ok(raw)
        } else {
            Err(&self.paths[(raw & !PATH) as usize])
        }
    }

    /// Replaces, in place, each end given by path that `find` knows by its port index.
    pub(crate) fn resolve(&mut self, find: impl Fn(&str) -> Option<u32>) {
        if self.paths.is_empty() {
            return;
        }
        for k in 0..self.ends.len() {
            let raw = self.ends[k];
            if raw & PATH != 0 {
                if let Some(i) = find(&self.paths[(raw & !PATH) as usize]) {
                    self.ends[k] = i;
                }
            }
        }
    }

    /// Set `k` as ports or unresolved paths.
    pub(crate) fn set(&self, k: usize) -> impl Iterator<Item = Result<u32, &str>> + '_ {
        self.raw_set(k).iter().map(|&raw| self.end(raw))
    }
}

impl FlatModel {
    /// The info of a symbol.
    pub fn sym(&self, s: SymId) -> &SymInfo {
        &self.syms[s.0 as usize]
    }

    /// The index in [`FlatModel::ports`] of the port at full path `path` (the last one, should
    /// two share a path). A scan over all ports: for diagnostics and occasional lookups.
    pub fn port_by_path(&self, path: &str) -> Option<usize> {
        self.ports.iter().rposition(|p| p.path == path)
    }

    /// The symbol named `name`.
    pub fn find(&self, name: &str) -> Option<SymId> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| SymId(i as u32))
    }

    /// The full name of a symbol (`""` for an id that is not one).
    pub fn name(&self, s: SymId) -> &str {
        self.names.get(s.0 as usize).unwrap_or("")
    }

    /// Creates a symbol.
    pub fn add_sym(&mut self, name: impl AsRef<str>, role: Role, attrs: VarAttrs) -> SymId {
        self.add_sym_shared(name, role, Arc::new(attrs))
    }

    /// Creates a symbol whose attributes are shared with others.
    pub fn add_sym_shared(
        &mut self,
        name: impl AsRef<str>,
        role: Role,
        attrs: Arc<VarAttrs>,
    ) -> SymId {
        self.add_sym_parts(&[name.as_ref()], role, attrs)
    }

    /// [`FlatModel::add_sym_shared`] with the name given as the concatenation of `parts` (no
    /// string is built for it).
    pub fn add_sym_parts(&mut self, parts: &[&str], role: Role, attrs: Arc<VarAttrs>) -> SymId {
        let id = SymId(self.syms.len() as u32);
        self.syms.push(SymInfo {
            role,
            attrs,
            der: None,
        });
        self.names.push(parts);
        id
    }

    /// The derivative symbol of `s`, created on first request.
    pub fn der_sym(&mut self, s: SymId) -> SymId {
        if let Some(d) = self.syms[s.0 as usize].der {
            return d;
        }
        let base = &self.syms[s.0 as usize].attrs;
        let unit_at = base.unit.as_ptr() as usize;
        let key = (unit_at, base.nominal.map(f64::to_bits));
        if self.der_attrs.is_empty() {
            self.der_attrs.resize(DER_ATTRS_SLOTS, None);
        }
        let slot = {
            use std::hash::BuildHasher;
            (rustc_hash::FxBuildHasher.hash_one(key) >> 32) as usize % DER_ATTRS_SLOTS
        };
        let attrs = match &self.der_attrs[slot] {
            Some((k, (_, a))) if *k == key => a.clone(),
            _ => {
                let unit = base.unit.clone();
                let nominal = base.nominal;
                let der_unit = match self.der_units.get(&unit_at) {
                    Some((_, u)) => u.clone(),
                    None => {
                        let u = t2t_domain::intern(&format!("{unit}/s"));
                        self.der_units.insert(unit_at, (unit.clone(), u.clone()));
                        u
                    }
                };
                let mut attrs = VarAttrs::new("");
                attrs.unit = der_unit;
                attrs.nominal = nominal;
                let a = Arc::new(attrs);
                self.der_attrs[slot] = Some((key, (unit, a.clone())));
                a
            }
        };
        let d = SymId(self.syms.len() as u32);
        self.syms.push(SymInfo {
            role: Role::Derivative { of: s },
            attrs,
            der: None,
        });
        self.names.push_around("der(", s.0 as usize, ")");
        self.syms[s.0 as usize].der = Some(d);
        d
    }

    /// The text of a connection equation, as written for diagnostics.
    pub fn connection_text(&self, t: ConnectionText) -> String {
        let var = |p: u32, k: u8| {
            let port = &self.ports[p as usize];
            let name = port
                .domain
                .variables()
                .get(k as usize)
                .map_or("?", |v| v.name);
            format!("{}.{name}", port.path)
        };
        match t {
            ConnectionText::Across { pa, pb, var: k } => format!("{} = {}", var(pa, k), var(pb, k)),
            ConnectionText::Flow { pa, pb, var: k } => {
                format!("{} + {} = 0", var(pa, k), var(pb, k))
            }
            ConnectionText::InStream { port, var: k } => {
                format!("inStream({}) = mix of the other ports", var(port, k))
            }
            ConnectionText::UnconnectedFlow { port, var: k } => {
                format!("{} = 0 (unconnected)", var(port, k))
            }
            ConnectionText::UnconnectedStream { port, var: k } => {
                let v = var(port, k);
                format!("inStream({v}) = {v} (unconnected)")
            }
            ConnectionText::Signal { input, output } => {
                format!(
                    "{}.u = {}.u",
                    self.ports[input as usize].path, self.ports[output as usize].path
                )
            }
        }
    }

    /// `c` written out as an equation: the residual (`a - b`, `a + b` or `a`) and origin that the
    /// connection would have had as an ordinary equation.
    pub fn connection_equation(&mut self, c: &ConnectionAlias) -> FlatEquation {
        let a = self.arena.sym(c.a);
        let residual = match c.b {
            None => a,
            Some(b) => {
                let b = self.arena.sym(b);
                if c.negate {
                    self.arena.sum(vec![a, b])
                } else {
                    self.arena.sub(a, b)
                }
            }
        };
        FlatEquation {
            residual,
            origin: EqOrigin {
                component: Arc::from(""),
                text: self.connection_text(c.text).into(),
                tag: None,
            },
        }
    }

    /// Printable name of a symbol.
    pub fn name_of(&self, s: SymId) -> String {
        self.names
            .get(s.0 as usize)
            .map_or_else(|| format!("sym{}", s.0), str::to_string)
    }

    /// Formats an expression with symbol names.
    pub fn show(&self, e: ExprId) -> String {
        self.arena.display_limited(e, &|s| self.name_of(s), 300)
    }
}

/// The attributes of derivative symbols for one unit and nominal value, with the unit they were
/// made for (see `FlatModel::der_attrs`).
type DerAttrs = (Arc<str>, Arc<VarAttrs>);

/// An entry of `FlatModel::der_attrs`: (address of the unit's text, nominal bits) and the
/// attributes.
type DerAttrsEntry = ((usize, Option<u64>), DerAttrs);

/// Entries of `FlatModel::der_attrs`.
const DER_ATTRS_SLOTS: usize = 256;

/// Builds a [`FlatModel`] from instances and connections.
#[derive(Debug, Default)]
pub struct Flattener {
    model: FlatModel,
    /// The attributes of each domain's port variables (by `Domain as usize`), built once: every
    /// port of the model would otherwise intern the same unit and doc strings again.
    port_attrs: Vec<Option<Vec<Arc<VarAttrs>>>>,
    /// The attributes of parameters, by unit (a parameter has a unit and nothing else).
    param_attrs: FxHashMap<String, Arc<VarAttrs>>,
    /// The shared texts given last for a type name and a medium name: consecutive instances and
    /// ports nearly always repeat them, and a comparison with the last is cheaper than the
    /// interning table's hash and lookup.
    last_type: Option<Arc<str>>,
    last_medium: Option<Arc<str>>,
    /// Component variables' attributes by the address and length of the variable's local name
    /// (see [`VarAttrsCache`]).
    var_attrs: VarAttrsCache,
}

/// The attributes last given to a component variable of each local name, so that the next
/// instance's variable of that name shares them when they are equal (a temperature starting at
/// the same value in every instance): one allocation of about 128 bytes per variable saved.
/// The name only says where to look: attributes are shared only when equal bit for bit, so a
/// name at a reused address is harmless.
#[derive(Debug, Default)]
struct VarAttrsCache(FxHashMap<(usize, usize), Arc<VarAttrs>>);

impl VarAttrsCache {
    /// Shared attributes equal to `attrs`, for a variable named `name`.
    fn share(&mut self, name: &str, attrs: VarAttrs) -> Arc<VarAttrs> {
        let key = (name.as_ptr() as usize, name.len());
        if let Some(a) = self.0.get(&key) {
            if same_attrs(a, &attrs) {
                return a.clone();
            }
        }
        // Names at ever new addresses (formatted per instance) would grow the map without end.
        if self.0.len() >= 4096 {
            self.0.clear();
        }
        let a = Arc::new(attrs);
        self.0.insert(key, a.clone());
        a
    }
}

/// Whether `a` and `b` are the same attributes, numbers compared bit for bit (`0.0` and `-0.0`
/// print differently; a NaN equals itself).
fn same_attrs(a: &VarAttrs, b: &VarAttrs) -> bool {
    let bits = |x: Option<f64>| x.map(f64::to_bits);
    a.unit == b.unit
        && bits(a.start) == bits(b.start)
        && a.fixed == b.fixed
        && bits(a.nominal) == bits(b.nominal)
        && bits(a.min) == bits(b.min)
        && bits(a.max) == bits(b.max)
        && a.state_select == b.state_select
        && a.doc == b.doc
}

/// `intern(s)`, answered by `last` when it holds the same text (then `last` is kept).
fn intern_after(last: &mut Option<Arc<str>>, s: &str) -> Arc<str> {
    match last {
        Some(a) if **a == *s => a.clone(),
        _ => last.insert(t2t_domain::intern(s)).clone(),
    }
}

/// The [`Sink`] of one instance being built: the flat model plus where the instance's ports
/// are, so the builder finds a port variable by index instead of by its path string.
struct InstanceSink<'m> {
    model: &'m mut FlatModel,
    /// Index in `model.ports` of the instance's first port; its ports follow in declaration
    /// order.
    first_port: usize,
    /// Number of ports of the instance.
    n_ports: usize,
    var_attrs: &'m mut VarAttrsCache,
}

impl InstanceSink<'_> {
    fn port(&self, port: usize) -> Option<&PortInfo> {
        if port < self.n_ports {
            self.model.ports.get(self.first_port + port)
        } else {
            None
        }
    }
}

impl Sink for InstanceSink<'_> {
    fn arena(&mut self) -> &mut Arena {
        &mut self.model.arena
    }
    fn new_variable(&mut self, path: String, attrs: VarAttrs) -> SymId {
        self.model.new_variable(path, attrs)
    }
    fn new_variable_at(&mut self, instance: &str, name: &str, attrs: VarAttrs) -> SymId {
        let attrs = self.var_attrs.share(name, attrs);
        self.model
            .add_sym_parts(&[instance, ".", name], Role::Variable, attrs)
    }
    fn port_variable(&mut self, port_path: &str, var: &str) -> Result<SymId, String> {
        self.model.port_variable(port_path, var)
    }
    fn in_stream(&mut self, port_path: &str, var: &str) -> Result<ExprId, String> {
        self.model.in_stream(port_path, var)
    }
    fn derivative(&mut self, s: SymId) -> Result<ExprId, String> {
        self.model.derivative(s)
    }
    fn equation(&mut self, residual: ExprId, origin: EqOrigin) {
        self.model.equation(residual, origin);
    }
    fn initial_equation(&mut self, residual: ExprId, origin: EqOrigin) {
        self.model.initial_equation(residual, origin);
    }
    fn instance_port_variable(&mut self, port: usize, var: usize) -> Option<SymId> {
        self.port(port)?.vars.get(var).copied()
    }
    fn instance_in_stream(&mut self, port: usize, var: usize) -> Option<ExprId> {
        let p = self.port(port)?;
        if p.domain.variables().get(var)?.kind != VarKind::Stream {
            return None;
        }
        let s = match p.in_stream[var] {
            Some(s) => s,
            None => {
                // The name is written straight into the name table from the port's path.
                let model = &mut *self.model;
                let p = &model.ports[self.first_port + port];
                let base = p.vars[var];
                let s = SymId(model.syms.len() as u32);
                model.syms.push(SymInfo {
                    role: Role::Variable,
                    attrs: model.syms[base.0 as usize].attrs.clone(),
                    der: None,
                });
                let vname = p.domain.variables()[var].name;
                model.names.push(&["inStream(", &p.path, ".", vname, ")"]);
                model.ports[self.first_port + port].in_stream[var] = Some(s);
                s
            }
        };
        Some(self.model.arena.sym(s))
    }
}

impl Flattener {
    /// An empty flattener.
    pub fn new() -> Self {
        Self::default()
    }

    /// A flattener with room reserved for about `components` component instances, so that the
    /// node, symbol and equation lists of a large model do not grow (and copy) step by step.
    /// Unused capacity of these front-to-back lists costs address space, not memory.
    pub fn with_capacity(components: usize) -> Self {
        let mut f = Self::default();
        // Generous per-component estimates, above what the largest generated models need (the
        // gas chain: about 51 nodes, 23 symbols of about 27 bytes of name, 15 equations and 2.5
        // ports per component): reserved but untouched pages are never faulted in, while a list
        // that outgrows its capacity below malloc's mmap threshold (up to 32 MiB) is copied
        // into a new block, every page of which is touched again.
        f.model.arena.reserve_nodes(components.saturating_mul(64));
        f.model.syms.reserve(components.saturating_mul(32));
        f.model.names.reserve(components.saturating_mul(32), 32);
        f.model.equations.reserve(components.saturating_mul(16));
        f.model.ports.reserve(components.saturating_mul(4));
        f.model.instances.reserve(components);
        f
    }

    /// Read access to the model built so far.
    pub fn model(&self) -> &FlatModel {
        &self.model
    }

    /// [`Flattener::add_parameter`] taking the name by value.
    pub fn add_parameter_named(&mut self, path: String, value: f64, unit: &str) -> ExprId {
        self.add_parameter(&path, value, unit)
    }

    /// Adds a parameter symbol named `path` with `value` (the name is copied into the model's
    /// name table).
    pub fn add_parameter(&mut self, path: &str, value: f64, unit: &str) -> ExprId {
        let attrs = match self.param_attrs.get(unit) {
            Some(a) => a.clone(),
            None => {
                let a = Arc::new(VarAttrs::new(unit));
                self.param_attrs.insert(unit.to_string(), a.clone());
                a
            }
        };
        let s = self
            .model
            .add_sym_shared(path, Role::Parameter { value }, attrs);
        self.model.arena.sym(s)
    }

    /// Adds a *free* parameter for trimming: an unknown constant in time (`der(p) = 0`) whose
    /// value the initial system determines from a target (an initial equation). `value` is the
    /// start guess.
    pub fn add_free_parameter(&mut self, path: &str, value: f64, unit: &str) -> ExprId {
        let attrs = VarAttrs::new(unit)
            .start(value)
            .nominal(value.abs().max(1e-12))
            .doc("free (trimmed) parameter");
        let s = self.model.add_sym(path, Role::Variable, attrs);
        let d = self.model.der_sym(s);
        let de = self.model.arena.sym(d);
        self.model.equations.push(FlatEquation {
            residual: de,
            origin: EqOrigin {
                component: path.rsplit_once('.').map_or("", |x| x.0).into(),
                text: format!("der({path}) = 0 (free parameter)").into(),
                tag: None,
            },
        });
        self.model.arena.sym(s)
    }

    /// Instantiates `component` at `path` with `params` (in the order of its declaration).
    ///
    /// # Errors
    /// When the component cannot build with these parameters.
    pub fn add_instance(
        &mut self,
        path: &str,
        component: &dyn Component,
        params: &[ParamValue],
        overrides: &VarOverrides,
    ) -> Result<(), BuildError> {
        let decl = component.decl();
        let first_port = self.model.ports.len();
        for p in &decl.ports {
            let medium = match &p.medium {
                MediumSpec::None => None,
                MediumSpec::Fixed(m) => Some(intern_after(&mut self.last_medium, m)),
                MediumSpec::Param(name) => {
                    let i = decl.params.iter().position(|d| &d.name == name);
                    match i.and_then(|i| params.get(i)) {
                        Some(ParamValue::Text(t)) => Some(intern_after(&mut self.last_medium, t)),
                        _ => None,
                    }
                }
            };
            let mut port_path = String::with_capacity(path.len() + 1 + p.name.len());
            port_path.push_str(path);
            port_path.push('.');
            port_path.push_str(&p.name);
            let templates = port_attrs_of(&mut self.port_attrs, p.domain);
            let variables = p.domain.variables();
            let vars: PortVars<SymId> = variables
                .iter()
                .zip(templates)
                .map(|(v, attrs)| {
                    self.model.add_sym_parts(
                        &[&port_path, ".", v.name],
                        Role::Variable,
                        attrs.clone(),
                    )
                })
                .collect();
            let has_streams = variables.iter().any(|v| v.kind == VarKind::Stream);
            let n = if has_streams { vars.len() } else { 0 };
            self.model.ports.push(PortInfo {
                path: port_path,
                domain: p.domain,
                medium,
                vars,
                in_stream: PortVars::filled(None, n),
            });
        }
        // One copy of the path for the instance list and every equation's origin.
        let shared: Arc<str> = Arc::from(path);
        self.model.instances.push(InstanceInfo {
            path: shared.clone(),
            type_name: intern_after(&mut self.last_type, &decl.name),
        });
        let mut sink = InstanceSink {
            model: &mut self.model,
            first_port,
            n_ports: decl.ports.len(),
            var_attrs: &mut self.var_attrs,
        };
        let mut b = Builder::new_shared(&mut sink, &shared, decl, params, overrides);
        component.build(&mut b)
    }

    /// Records a connection set (two or more port paths).
    pub fn connect(&mut self, ports: Vec<String>) {
        self.model
            .connections
            .push(ports.into_iter().map(PortRef::Path));
    }

    /// Room for `sets` more connection sets with `ends` ends in all.
    pub(crate) fn reserve_connections(&mut self, sets: usize, ends: usize) {
        let c = &mut self.model.connections;
        c.set_ends.reserve(sets);
        c.ends.reserve(ends);
    }

    /// Records a connection set of ports given by index or path.
    pub(crate) fn connect_refs(&mut self, ports: impl IntoIterator<Item = PortRef>) {
        self.model.connections.push(ports);
    }

    /// Generates the connection equations and returns the flat model.
    ///
    /// # Errors
    /// Every connection problem found (unknown ports, domain or medium mismatches, signal inputs
    /// driven twice or not at all).
    pub fn finish(self) -> Result<FlatModel, Vec<CompileError>> {
        let (model, errors) = self.finish_parts();
        if errors.is_empty() {
            Ok(model)
        } else {
            Err(errors)
        }
    }

    /// [`Flattener::finish`] returning the model also when connecting failed (for diagnostics).
    pub(crate) fn finish_parts(mut self) -> (FlatModel, Vec<CompileError>) {
        let errors = crate::connect::connect(&mut self.model);
        (self.model, errors)
    }
}

/// The attributes of the port variables of `domain`, in [`Domain::variables`] order.
fn port_attrs_of(cache: &mut Vec<Option<Vec<Arc<VarAttrs>>>>, domain: Domain) -> &[Arc<VarAttrs>] {
    let i = domain as usize;
    if cache.len() <= i {
        cache.resize(i + 1, None);
    }
    cache[i].get_or_insert_with(|| {
        // Potentials and stream values start at their nominal magnitude (a pressure of 1 bar,
        // 300 K...) so that first Newton iterations never see p = 0 or T = 0; flows start at
        // zero.
        let physical_zero_invalid = matches!(domain, Domain::Gas | Domain::Liquid | Domain::Heat);
        domain
            .variables()
            .iter()
            .map(|v| {
                let mut attrs = VarAttrs::new(v.unit).nominal(v.nominal).doc(v.doc);
                if physical_zero_invalid && matches!(v.kind, VarKind::Across | VarKind::Stream) {
                    attrs.start = Some(v.nominal);
                }
                Arc::new(attrs)
            })
            .collect()
    })
}

impl Sink for FlatModel {
    fn arena(&mut self) -> &mut Arena {
        &mut self.arena
    }

    fn new_variable(&mut self, path: String, attrs: VarAttrs) -> SymId {
        self.add_sym(path, Role::Variable, attrs)
    }

    fn port_variable(&mut self, port_path: &str, var: &str) -> Result<SymId, String> {
        let i = self
            .port_by_path(port_path)
            .ok_or_else(|| format!("no port `{port_path}`"))?;
        let p = &self.ports[i];
        let k = p
            .domain
            .variables()
            .iter()
            .position(|v| v.name == var)
            .ok_or_else(|| format!("port `{port_path}` ({}) has no variable `{var}`", p.domain))?;
        Ok(p.vars[k])
    }

    fn in_stream(&mut self, port_path: &str, var: &str) -> Result<ExprId, String> {
        let i = self
            .port_by_path(port_path)
            .ok_or_else(|| format!("no port `{port_path}`"))?;
        let p = &self.ports[i];
        let vars = p.domain.variables();
        let k = vars
            .iter()
            .position(|v| v.name == var && v.kind == VarKind::Stream)
            .ok_or_else(|| {
                format!(
                    "port `{port_path}` ({}) has no stream variable `{var}`",
                    p.domain
                )
            })?;
        let s = match p.in_stream[k] {
            Some(s) => s,
            None => {
                let name = format!("inStream({port_path}.{var})");
                let attrs = self.syms[p.vars[k].0 as usize].attrs.clone();
                let s = self.add_sym_shared(name, Role::Variable, attrs);
                self.ports[i].in_stream[k] = Some(s);
                s
            }
        };
        Ok(self.arena.sym(s))
    }

    fn derivative(&mut self, s: SymId) -> Result<ExprId, String> {
        match self.syms.get(s.0 as usize).map(|i| &i.role) {
            Some(Role::Parameter { .. }) => Ok(self.arena.zero()),
            Some(_) => {
                let d = self.der_sym(s);
                Ok(self.arena.sym(d))
            }
            None => Err(format!("unknown symbol {}", s.0)),
        }
    }

    fn equation(&mut self, residual: ExprId, origin: EqOrigin) {
        self.equations.push(FlatEquation { residual, origin });
    }

    fn initial_equation(&mut self, residual: ExprId, origin: EqOrigin) {
        self.initial_equations
            .push(FlatEquation { residual, origin });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_share_attributes_by_unit_and_nominal() {
        let mut m = FlatModel::default();
        let attrs = |unit: &str, nominal: f64| VarAttrs::new(unit).nominal(nominal);
        // More distinct nominals than the table has slots, then the first ones again.
        let n = DER_ATTRS_SLOTS + 10;
        let syms: Vec<SymId> = (0..2 * n)
            .map(|i| m.add_sym(format!("x{i}"), Role::Variable, attrs("Pa", (i % n) as f64)))
            .collect();
        let ders: Vec<SymId> = syms.iter().map(|&s| m.der_sym(s)).collect();
        for (i, &d) in ders.iter().enumerate() {
            let a = &m.sym(d).attrs;
            assert_eq!(&*a.unit, "Pa/s");
            assert_eq!(a.nominal, Some((i % n) as f64));
            assert_eq!(m.name(d), format!("der(x{i})"));
        }
        let t1 = m.add_sym("t1", Role::Variable, attrs("K", 300.0));
        let t2 = m.add_sym("t2", Role::Variable, attrs("K", 300.0));
        let (d1, d2) = (m.der_sym(t1), m.der_sym(t2));
        assert!(Arc::ptr_eq(&m.sym(d1).attrs, &m.sym(d2).attrs));
        assert_eq!(m.der_sym(t1), d1);
    }

    #[test]
    fn variables_share_attributes_only_when_equal_bit_for_bit() {
        let mut c = VarAttrsCache::default();
        let t = VarAttrs::new("K")
            .start(300.0)
            .nominal(300.0)
            .doc("temperature");
        let a = c.share("T", t.clone());
        let b = c.share("T", t.clone());
        assert!(Arc::ptr_eq(&a, &b));
        // Another start, sign of zero, NaN, fixed flag or doc: new attributes.
        for other in [
            t.clone().start(301.0),
            VarAttrs::new("K").start(0.0),
            VarAttrs::new("K").start(-0.0),
            t.clone().fixed_start(300.0),
            t.clone().doc("other"),
        ] {
            let d = c.share("T", other.clone());
            assert!(!Arc::ptr_eq(&a, &d));
            assert_eq!(*d, other);
            assert!(same_attrs(&d, &other));
        }
        let n = VarAttrs::new("1").start(f64::NAN);
        let x = c.share("x", n.clone());
        assert!(Arc::ptr_eq(&x, &c.share("x", n)));
        assert!(!same_attrs(
            &VarAttrs::new("K").start(0.0),
            &VarAttrs::new("K").start(-0.0)
        ));
    }

    #[test]
    fn interning_after_the_last_text_shares_it_and_follows_changes() {
        let mut last = None;
        let a = intern_after(&mut last, "Air");
        let b = intern_after(&mut last, &String::from("Air"));
        assert!(Arc::ptr_eq(&a, &b));
        assert!(Arc::ptr_eq(&a, &t2t_domain::intern("Air")));
        let c = intern_after(&mut last, "Water");
        assert_eq!(&*c, "Water");
        assert_eq!(last.as_deref(), Some("Water"));
        assert_eq!(&*intern_after(&mut last, "Air"), "Air");
    }

    #[test]
    fn every_domain_fits_in_place_and_port_vars_read_as_slices() {
        for d in Domain::ALL {
            assert!(d.variables().len() <= MAX_PORT_VARS, "{d}");
        }
        let mut v: PortVars<SymId> = (3..6).map(SymId).collect();
        assert_eq!(&v[..], &[SymId(3), SymId(4), SymId(5)]);
        v[1] = SymId(9);
        assert_eq!(
            format!("{v:?}"),
            format!("{:?}", vec![SymId(3), SymId(9), SymId(5)])
        );
        let s = PortVars::filled(None::<SymId>, 2);
        assert_eq!(format!("{s:?}"), "[None, None]");
        assert!(PortVars::filled(0u8, 0).is_empty());
    }
}
