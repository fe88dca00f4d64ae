//! Loading a model file and its subsystem files.

use crate::convert::{Ctx, ModelSink};
use crate::diag::{codes, did_you_mean, Diagnostic};
use crate::schema::{Component, ComponentKind, FileIdx, ModelFile, PortPath};
use crate::span::{FileId, SourceMap, Span};
use crate::syntax::{self, SyntaxError};
use std::collections::HashMap;
use std::path::{Component as PathComp, Path, PathBuf};

/// A loaded netlist: the root model file and every subsystem file it uses (each file once).
#[derive(Clone, Debug)]
pub struct Netlist {
    /// All successfully parsed model files; subsystem components refer to them by [`FileIdx`].
    pub files: Vec<ModelFile>,
    /// The root file.
    pub root: FileIdx,
    /// Source text of every file read (including ones that failed to parse).
    pub sources: SourceMap,
}

impl Netlist {
    /// The root model.
    pub fn root_file(&self) -> &ModelFile {
        &self.files[self.root.0]
    }

    /// The model file with index `idx`.
    pub fn file(&self, idx: FileIdx) -> Option<&ModelFile> {
        self.files.get(idx.0)
    }

    /// Every model-file instance in the hierarchy, depth first in file order: `(instance path,
    /// file)`, starting with `("", root)`; e.g. `("eng1.hpc", FileIdx(2))`. Subsystems that could
    /// not be loaded (missing file, syntax error, include cycle) are skipped.
    pub fn instances(&self) -> Vec<(String, FileIdx)> {
        let mut out = Vec::new();
        let mut stack = vec![(String::new(), self.root, 0usize)];
        while let Some((path, idx, depth)) = stack.pop() {
            let Some(m) = self.file(idx) else { continue };
            out.push((path.clone(), idx));
            if depth > 64 {
                continue;
            }
            for c in m.components.iter().rev() {
                if let Some(ComponentKind::File {
                    file: Some(sub), ..
                }) = &c.kind
                {
                    let p = if path.is_empty() {
                        c.name.value.clone()
                    } else {
                        format!("{path}.{}", c.name.value)
                    };
                    stack.push((p, *sub, depth + 1));
                }
            }
        }
        out
    }

    /// Display name of a model file.
    pub fn file_name(&self, idx: FileIdx) -> &str {
        self.file(idx)
            .map(|f| self.sources.name(f.file))
            .unwrap_or("<unknown>")
    }
}

/// Options for [`load_with`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Display file names relative to this directory when they lie below it (e.g. the workspace
    /// root), so rendered messages are machine-independent. Otherwise names are shown as given.
    pub display_base: Option<PathBuf>,
    /// In-memory files `(path, text)`, consulted before the disk (paths compared after lexical
    /// normalization, e.g. `a/./b.ron` = `a/b.ron`). Lets tests build multi-file models without
    /// touching the file system; see [`load_virtual`].
    pub virtual_files: Vec<(PathBuf, String)>,
}

/// Loads the model file at `path` and its subsystems (rust-analyzer style).
///
/// Returns the netlist whenever the root file could be read, plus every diagnostic found. The
/// netlist may be partial when there are errors (check `diags.iter().any(Diagnostic::is_error)`
/// before compiling): if the root file has a syntax error its [`ModelFile`] is empty; a subsystem
/// file that could not be loaded or parsed leaves its component's `file: None`. `None` is returned
/// only when the root file cannot be read (the diagnostic then has no source text).
pub fn load(path: impl AsRef<Path>) -> (Option<Netlist>, Vec<Diagnostic>) {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with options.
pub fn load_with(path: impl AsRef<Path>, opts: &LoadOptions) -> (Option<Netlist>, Vec<Diagnostic>) {
    let path = path.as_ref();
    let mut l = Loader::new(opts);
    let name = l.display(path);
    match l.read(path) {
        Ok(text) => {
            if let Some(c) = l.canon(path) {
                l.by_canon.insert(c, None);
            }
            let root = l.parse_text(&name, path, text, String::new(), None);
            l.finish(root)
        }
        Err(e) => {
            let id = l.sources.add(name.clone(), path, "");
            l.diags.push(Diagnostic::error(
                codes::IO,
                format!("cannot read `{name}`: {e}"),
                Span::new(id, 0, 0),
            ));
            (None, l.diags)
        }
    }
}

/// Loads `root` from a set of in-memory files `(path, text)` (subsystem `file:` references resolve
/// among them, relative to the including file, then on disk).
///
/// ```
/// let (n, diags) = t2t_netlist::load_virtual(
///     "m/main.ron",
///     &[
///         ("m/main.ron", r#"Model(components: { "s": (file: "sub.ron") })"#),
///         ("m/sub.ron", r#"Model()"#),
///     ],
/// );
/// assert!(diags.is_empty());
/// assert_eq!(n.unwrap().files.len(), 2);
/// ```
pub fn load_virtual(root: &str, files: &[(&str, &str)]) -> (Option<Netlist>, Vec<Diagnostic>) {
    let opts = LoadOptions {
        display_base: None,
        virtual_files: files
            .iter()
            .map(|(p, t)| (normalize(Path::new(p)), t.to_string()))
            .collect(),
    };
    load_with(root, &opts)
}

/// Loads a model from text; `name` is used in messages and as the base for subsystem paths.
pub fn load_str(name: &str, text: &str) -> (Option<Netlist>, Vec<Diagnostic>) {
    load_string(name, text.to_string())
}

/// [`load_str`] of a text the netlist keeps (as its source, for diagnostics) instead of a copy.
pub fn load_string(name: &str, text: String) -> (Option<Netlist>, Vec<Diagnostic>) {
    let opts = LoadOptions::default();
    let mut l = Loader::new(&opts);
    let path = Path::new(name);
    if let Ok(c) = path.canonicalize() {
        l.by_canon.insert(c, None);
    }
    let root = l.parse_text(name, path, text, String::new(), None);
    l.finish(root)
}

struct Loader<'o> {
    opts: &'o LoadOptions,
    sources: SourceMap,
    files: Vec<ModelFile>,
    diags: Vec<Diagnostic>,
    /// canonical path -> loaded file (None while still loading or if it failed to parse)
    by_canon: HashMap<PathBuf, Option<FileIdx>>,
    /// Files being loaded: (canonical path, display name, span of the `file:` that included it).
    stack: Vec<(PathBuf, String, Option<Span>)>,
}

/// Lexically normalizes `a/./b/../c` to `a/c`.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            PathComp::CurDir => {}
            PathComp::ParentDir => match out.components().next_back() {
                Some(PathComp::Normal(_)) => {
                    out.pop();
                }
                Some(PathComp::RootDir) | Some(PathComp::Prefix(_)) => {}
                _ => out.push(".."),
            },
            other => out.push(other.as_os_str()),
        }
    }
    out
}

impl<'o> Loader<'o> {
    fn new(opts: &'o LoadOptions) -> Self {
        Loader {
            opts,
            sources: SourceMap::new(),
            files: Vec::new(),
            diags: Vec::new(),
            by_canon: HashMap::new(),
            stack: Vec::new(),
        }
    }

    fn virtual_file(&self, path: &Path) -> Option<&str> {
        let n = normalize(path);
        self.opts
            .virtual_files
            .iter()
            .find(|(p, _)| normalize(p) == n)
            .map(|(_, t)| t.as_str())
    }

    /// Identity of a file: normalized path for in-memory files, else the canonical path.
    fn canon(&self, path: &Path) -> Option<PathBuf> {
        if self.virtual_file(path).is_some() {
            return Some(normalize(path));
        }
        path.canonicalize().ok()
    }

    fn read(&self, path: &Path) -> std::io::Result<String> {
        match self.virtual_file(path) {
            Some(t) => Ok(t.to_string()),
            None => std::fs::read_to_string(path),
        }
    }

    fn display(&self, path: &Path) -> String {
        if self.virtual_file(path).is_some() {
            return normalize(path).to_string_lossy().replace('\\', "/");
        }
        if let Some(base) = &self.opts.display_base {
            let base = base.canonicalize().unwrap_or_else(|_| base.clone());
            let abs = path
                .canonicalize()
                .or_else(|_| std::env::current_dir().map(|d| normalize(&d.join(path))))
                .unwrap_or_else(|_| path.to_path_buf());
            if let Ok(rel) = abs.strip_prefix(&base) {
                return rel.to_string_lossy().replace('\\', "/");
            }
        }
        normalize(path).to_string_lossy().replace('\\', "/")
    }

    fn finish(mut self, root: Option<FileIdx>) -> (Option<Netlist>, Vec<Diagnostic>) {
        self.check_subsystem_ports();
        self.diags
            .sort_by_key(|d| (d.primary.file, d.primary.start));
        let net = root.map(|root| Netlist {
            files: self.files,
            root,
            sources: self.sources,
        });
        (net, self.diags)
    }

    /// Parses `text` as a model file and then loads its subsystems.
    fn parse_text(
        &mut self,
        name: &str,
        path: &Path,
        text: String,
        prefix: String,
        included_by: Option<Span>,
    ) -> Option<FileIdx> {
        // The file's id is known before the source map takes the text: parsing and conversion
        // borrow `text` (the tree points into it), then it moves into the map, without a copy.
        let id = self.sources.next_id();
        let canon = self.canon(path).unwrap_or_else(|| normalize(path));
        let mut ctx = Ctx {
            src: &text,
            file: id,
            prefix: prefix.clone(),
            diags: Vec::new(),
            bad_conns: Vec::new(),
        };
        // Components and connections are converted while they are parsed; after a syntax error
        // that partial conversion (and its diagnostics) is dropped, as if it never happened.
        let mut sink = ModelSink::new(&mut ctx);
        let tree = syntax_check(&text, id, &mut self.diags, &mut sink);
        let streamed = sink.into_model();
        let model = tree.map(|tree| {
            let model = ctx.model(&tree, streamed);
            self.diags.append(&mut ctx.diags);
            model
        });
        let added = self.sources.add(name, path, text);
        debug_assert_eq!(added, id);
        let Some(model) = model else {
            self.by_canon.insert(canon, None);
            if included_by.is_none() && self.files.is_empty() {
                // The root: keep an empty model so the caller still gets the source map.
                let mut m = ModelFile::empty(id, Span::new(id, 0, 0));
                m.instance_path = prefix;
                self.files.push(m);
                return Some(FileIdx(0));
            }
            return None;
        };
        let idx = FileIdx(self.files.len());
        self.files.push(model);
        self.by_canon.insert(canon.clone(), Some(idx));
        self.stack.push((canon, name.to_string(), included_by));
        self.load_subsystems(idx, path);
        self.stack.pop();
        Some(idx)
    }

    fn load_subsystems(&mut self, idx: FileIdx, path: &Path) {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let subs: Vec<(usize, String, Span, String)> = self.files[idx.0]
            .components
            .iter()
            .enumerate()
            .filter_map(|(i, c)| match &c.kind {
                Some(ComponentKind::File { path, .. }) => {
                    Some((i, path.value.clone(), path.span, c.name.value.clone()))
                }
                _ => None,
            })
            .collect();
        let prefix = self.files[idx.0].instance_path.clone();
        for (ci, rel, span, cname) in subs {
            let inst = if prefix.is_empty() {
                cname.clone()
            } else {
                format!("{prefix}.{cname}")
            };
            let target = dir.join(&rel);
            let resolved = self.load_one(&target, &rel, span, inst);
            if let Some(ComponentKind::File { file, .. }) =
                &mut self.files[idx.0].components[ci].kind
            {
                *file = resolved;
            }
        }
    }

    fn load_one(&mut self, target: &Path, rel: &str, span: Span, inst: String) -> Option<FileIdx> {
        let canon = self.canon(target);
        if let Some(c) = &canon {
            if let Some(pos) = self.stack.iter().position(|(p, _, _)| p == c) {
                let mut chain: Vec<String> = self.stack[pos..]
                    .iter()
                    .map(|(_, n, _)| format!("`{n}`"))
                    .collect();
                chain.push(format!("`{}`", self.stack[pos].1));
                let mut d = Diagnostic::error(
                    codes::INCLUDE_CYCLE,
                    format!("subsystem files include each other: {}", chain.join(" -> ")),
                    span,
                )
                .with_primary_label(format!("includes `{}` again", self.stack[pos].1))
                .with_path(inst);
                for (_, n, inc) in &self.stack[pos + 1..] {
                    if let Some(s) = inc {
                        d = d.with_label(*s, format!("includes `{n}`"));
                    }
                }
                d = d.with_hint(
                    "a model cannot contain itself; remove one of the `file:` references",
                );
                self.diags.push(d);
                return None;
            }
            if let Some(done) = self.by_canon.get(c) {
                return *done;
            }
        }
        let name = self.display(target);
        let text = match (&canon, self.read(target)) {
            (Some(_), Ok(t)) => t,
            (_, res) => {
                let reason = match res {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => e.to_string(),
                    _ => "file not found".to_string(),
                };
                let hint = missing_file_hint(target, &self.opts.virtual_files);
                let d = Diagnostic::error(
                    codes::MISSING_FILE,
                    format!("cannot load subsystem file `{rel}` (resolved to `{name}`): {reason}"),
                    span,
                )
                .with_primary_label("subsystem file not found")
                .with_path(inst)
                .with_hint_opt(hint)
                .with_note("subsystem paths are relative to the directory of the including file");
                self.diags.push(d);
                return None;
            }
        };
        self.parse_text(&name, target, text, inst, Some(span))
    }

    /// A path `sub.port` into a subsystem must name a port the subsystem exposes.
    fn check_subsystem_ports(&mut self) {
        let mut new = Vec::new();
        for m in &self.files {
            // Both checks below only concern subsystem instances: skip files without any (the
            // per-path work, a `format!` per connection path, is then saved).
            let has_subsystems = m
                .components
                .iter()
                .any(|c| matches!(c.kind, Some(ComponentKind::File { file: Some(_), .. })));
            if !has_subsystems {
                continue;
            }
            // Components by name (the first of a name, as `ModelFile::component` finds it): a
            // linear `component()` per connection path made this check quadratic.
            let mut by_name: HashMap<&str, &Component> = HashMap::with_capacity(m.components.len());
            for c in &m.components {
                by_name.entry(c.name.value.as_str()).or_insert(c);
            }
            let check = |pp: &PortPath, local: &str, new: &mut Vec<Diagnostic>| {
                if pp.segments.len() < 2 {
                    return;
                }
                let Some(&c) = pp.head().and_then(|h| by_name.get(h)) else {
                    return;
                };
                let Some(ComponentKind::File {
                    file: Some(sub), ..
                }) = &c.kind
                else {
                    return;
                };
                let Some(sm) = self.files.get(sub.0) else {
                    return;
                };
                let port = pp.segment_name(1).unwrap_or("");
                if sm.port(port).is_some() {
                    return;
                }
                let names: Vec<&str> = sm.ports.iter().map(|p| p.name.value.as_str()).collect();
                let seg = &pp.segments[1];
                let span = pp.span.range_within_string_text(
                    self.sources.text(m.file),
                    seg.range.start as usize,
                    seg.range.end as usize,
                );
                let hint = match did_you_mean(port, &names) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None if names.is_empty() => format!(
                        "`{}` exposes no ports; add a `ports:` map to it",
                        self.sources.name(sm.file)
                    ),
                    None => format!("exposed ports: {}", names.join(", ")),
                };
                let path = if m.instance_path.is_empty() {
                    local.to_string()
                } else {
                    format!("{}.{local}", m.instance_path)
                };
                new.push(
                    Diagnostic::error(
                        codes::UNKNOWN_SUBSYSTEM_PORT,
                        format!("subsystem `{}` has no port `{port}`", c.name.value),
                        span,
                    )
                    .with_primary_label(format!("not exposed by `{}`", self.sources.name(sm.file)))
                    .with_path(path)
                    .with_hint(hint),
                );
            };
            // `params` of a subsystem instance set the subsystem's model parameters.
            for c in &m.components {
                let Some(ComponentKind::File {
                    file: Some(sub), ..
                }) = &c.kind
                else {
                    continue;
                };
                let Some(sm) = self.files.get(sub.0) else {
                    continue;
                };
                for b in &c.params {
                    if sm.parameters.iter().any(|p| p.name.value == b.name.value) {
                        continue;
                    }
                    let names: Vec<&str> = sm
                        .parameters
                        .iter()
                        .map(|p| p.name.value.as_str())
                        .collect();
                    let hint = match did_you_mean(&b.name.value, &names) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None if names.is_empty() => {
                            format!("`{}` declares no `parameters`", self.sources.name(sm.file))
                        }
                        None => format!("its parameters: {}", names.join(", ")),
                    };
                    let local = format!("{}.{}", c.name.value, b.name.value);
                    let path = if m.instance_path.is_empty() {
                        local
                    } else {
                        format!("{}.{local}", m.instance_path)
                    };
                    new.push(
                        Diagnostic::error(
                            codes::UNKNOWN_SUBSYSTEM_PARAM,
                            format!(
                                "subsystem `{}` has no parameter `{}`",
                                c.name.value, b.name.value
                            ),
                            b.name.span,
                        )
                        .with_primary_label(format!(
                            "not a parameter of `{}`",
                            self.sources.name(sm.file)
                        ))
                        .with_path(path)
                        .with_hint(hint),
                    );
                }
            }
            for (i, conn) in m.connections.iter().enumerate() {
                for pp in &conn.paths {
                    check(pp, &format!("connections[{i}]"), &mut new);
                }
            }
            for p in &m.ports {
                check(&p.target, &p.name.value, &mut new);
            }
        }
        self.diags.extend(new);
    }
}

fn missing_file_hint(target: &Path, virt: &[(PathBuf, String)]) -> Option<String> {
    let dir = target.parent()?;
    let want = target.file_name()?.to_string_lossy().to_string();
    let mut names: Vec<String> = std::fs::read_dir(if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    })
    .map(|rd| {
        rd.filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect()
    })
    .unwrap_or_default();
    let ndir = normalize(dir);
    for (p, _) in virt {
        let p = normalize(p);
        if p.parent().map(normalize) == Some(ndir.clone()) {
            if let Some(n) = p.file_name() {
                names.push(n.to_string_lossy().to_string());
            }
        }
    }
    names.retain(|n| n.ends_with(".ron"));
    names.sort();
    names.dedup();
    if names.is_empty() {
        return Some("there are no .ron files in that directory".into());
    }
    let mut h = did_you_mean(&want, &names)
        .map(|s| format!("did you mean `{s}`? "))
        .unwrap_or_default();
    let shown: Vec<&str> = names.iter().take(12).map(String::as_str).collect();
    h.push_str(&format!(
        ".ron files there: {}{}",
        shown.join(", "),
        if names.len() > 12 { ", ..." } else { "" }
    ));
    Some(h)
}

/// Files at least this large skip the `ron` cross-check when they are plain (see
/// [`syntax_check`]); smaller ones, i.e. every hand-written model, are always checked by both.
const RON_CHECK_MAX: usize = 1 << 20;

/// Parses with our parser and double-checks with ron; returns the tree if our parser succeeded.
/// A syntax error is reported with ron's message and position when ron also rejects the text.
///
/// A large file that our parser accepts and finds plain ([`syntax::Parsed::plain`]: written only
/// with constructs on which both parsers agree, as generated files are) is not given to ron: ron
/// would accept it too, and its pass cost as much as our parse.
fn syntax_check<'t>(
    text: &'t str,
    id: FileId,
    diags: &mut Vec<Diagnostic>,
    sink: &mut dyn syntax::Sink<'t>,
) -> Option<syntax::SVal<'t>> {
    let ours = syntax::parse_with(text, id, Some(sink));
    let trust_ours = matches!(&ours, Ok(p) if p.plain && text.len() >= RON_CHECK_MAX);
    // Validation only: `IgnoredAny` walks the same grammar as `ron::Value` without building a tree.
    let theirs = if trust_ours {
        None
    } else {
        ron::from_str::<serde::de::IgnoredAny>(text).err()
    };
    if ours.is_ok() && theirs.is_none() {
        return ours.ok().map(|p| p.value);
    }
    // Error paths only: the line table of the text, for ron's line:column positions.
    let file = crate::span::SourceFile::new("", "", text);
    let ron_span = |e: &ron::error::SpannedError| {
        let s = file.offset_of(e.span.start.line, e.span.start.col);
        let end = text
            .get(s..)
            .and_then(|r| r.chars().next())
            .map(|c| s + c.len_utf8())
            .unwrap_or(s);
        Span::new(id, s, end)
    };
    match (&ours, theirs) {
        (Ok(_), None) => {}
        (Err(e), None) => diags.push(
            Diagnostic::error(codes::SYNTAX, format!("syntax error: {}", e.msg), e.span)
                .with_primary_label("here"),
        ),
        (res, Some(re)) => {
            let span = ron_span(&re);
            let mut d =
                Diagnostic::error(codes::SYNTAX, format!("syntax error: {}", re.code), span);
            match res {
                Err(e)
                    if e.span.start == span.start
                        || file.line_col(e.span.start).0 == file.line_col(span.start).0 =>
                {
                    d = d.with_primary_label(e.msg.clone());
                }
                Err(e) => {
                    d = d
                        .with_primary_label("here")
                        .with_label(e.span, e.msg.clone());
                }
                Ok(_) => d = d.with_primary_label("here"),
            }
            if let Err(SyntaxError {
                help: Some((s, h)), ..
            }) = res
            {
                d = d.with_label(*s, h.clone());
            }
            diags.push(d);
        }
    }
    if let (
        Err(SyntaxError {
            help: Some((s, h)), ..
        }),
        Some(d),
    ) = (&ours, diags.last_mut())
    {
        if d.code == codes::SYNTAX && !d.labels.iter().any(|(ls, _)| ls == s) {
            d.labels.push((*s, h.clone()));
        }
    }
    ours.ok().map(|p| p.value)
}

#[allow(dead_code)]
fn _assert_send() {
    fn s<T: Send + Sync>() {}
    s::<Netlist>();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::tests::{mutate_with, Rng};

    /// The model and diagnostics of `text`, converted from the full tree or streamed.
    fn convert_model(text: &str, stream: bool) -> (ModelFile, Vec<Diagnostic>) {
        let id = FileId(0);
        let mut ctx = Ctx {
            src: text,
            file: id,
            prefix: String::new(),
            diags: Vec::new(),
            bad_conns: Vec::new(),
        };
        let (tree, partial) = if stream {
            let mut sink = ModelSink::new(&mut ctx);
            let p = syntax::parse_with(text, id, Some(&mut sink)).expect("parses");
            (p.value, sink.into_model())
        } else {
            let p = syntax::parse(text, id).expect("parses");
            (p.value, ModelFile::empty(id, Span::default()))
        };
        let m = ctx.model(&tree, partial);
        (m, ctx.diags)
    }

    /// (model, diagnostics sorted as the loader sorts them) of `text`, converted from the full
    /// tree or streamed.
    fn convert(text: &str, stream: bool) -> String {
        let (m, mut diags) = convert_model(text, stream);
        diags.sort_by_key(|d| (d.primary.file, d.primary.start));
        format!("{m:#?}\n{diags:#?}")
    }

    #[test]
    fn streamed_conversion_equals_tree_conversion() {
        for text in [
            r#"Model(
                components: { "R1": (type: "R", params: { "R": 1.0, "R": 2 }), "R1": (type: "X"),
                    a: (type: "Y"), 3: (type: "Z"), "b c": (file: "x.ron", type: "T"),
                    "C": (type: "C", start: { "v": 1.0 }, fixed: ["v", "w"]) },
                connections: [["R1.p", "C.p"], ["R1.p", "R1.p"], ["Q.x"], "bad", [1, "R1"], ["C..p", "C.n"]],
                components: { "D": (type: "Diode") },
                connections: [["D.p", "D.n"]],
                foo: 1,
                ports: { "p": "R1.p", "q": "Nope.x" },
            )"#,
            r#"Model(components: Some({ "A": (type: "T"), "A": (type: "U") }),
                connections: Some([["A.p", "B.q"]]), components: { "B": (type: "T") })"#,
            r#"Thing(doc: "x", components: { "A": (type: "T") }, connections: [["A.p", "A.q"]])"#,
            r#"(components: { "A": (type: "T"), "A": (typ: "T"), "\u{e9}\n": (type: "T") },
                connections: [], steady_state: ["A", "Z.x"])"#,
            r#"Model(connections: [["x.p", "y.p"]], components: {}, components: { "x": (type: "T") })"#,
            r#"[Model(components: { "A": (type: "T") })]"#,
        ] {
            assert_eq!(convert(text, false), convert(text, true), "{text}");
        }
    }

    /// Everything loading `text` gives (syntax result, plainness, model, sorted diagnostics),
    /// with or without the conversion straight from the text.
    fn outcome(text: &str, fast: bool) -> String {
        outcome_hits(text, fast).0
    }

    /// [`outcome`] and how many entries took the fast path.
    fn outcome_hits(text: &str, fast: bool) -> (String, usize) {
        let id = FileId(0);
        let mut ctx = Ctx {
            src: text,
            file: id,
            prefix: String::new(),
            diags: Vec::new(),
            bad_conns: Vec::new(),
        };
        let mut sink = ModelSink::new(&mut ctx);
        if !fast {
            sink = sink.without_fast_path();
        }
        let parsed = syntax::parse_with(text, id, Some(&mut sink));
        let hits = sink.fast_hits;
        let partial = sink.into_model();
        let out = match parsed {
            Err(e) => format!("{e:?}"),
            Ok(p) => {
                let m = ctx.model(&p.value, partial);
                let mut diags = std::mem::take(&mut ctx.diags);
                diags.sort_by_key(|d| (d.primary.file, d.primary.start));
                let caps: Vec<_> = m
                    .components
                    .iter()
                    .map(|c| c.params.len() + c.start.len() + c.fixed.len())
                    .chain(m.connections.iter().map(|c| c.paths.capacity()))
                    .collect();
                format!("plain: {}\n{m:#?}\n{diags:#?}\n{caps:?}", p.plain)
            }
        };
        (out, hits)
    }

    /// A random model in the style of the generated ones, with the odd unusual or wrong entry.
    fn generated_like(r: &mut Rng) -> String {
        const WS: &[&str] = &[
            "", " ", " ", "\n  ", "\t", "\r\n", "\u{a0}", "/* c */", "// c\n",
        ];
        const KEYS: &[&str] = &[
            "\"P1\"",
            "\"O2\"",
            "\"P1\"",
            "\"src\"",
            "\"a b\"",
            "\"1x\"",
            "\"Q\\u{41}\"",
            "x",
            "3",
            "\"\"",
        ];
        const VALUES: &[&str] = &[
            "1e-4",
            "0.8",
            "199990.0",
            "300.0",
            "-2",
            "10",
            "1e400",
            "123456789012345678901",
            "+1",
            ".5",
            "1.",
            "0x1F",
            "inf",
            "-inf",
            "NaN",
            "true",
            "false",
            "\"R*C\"",
            "\"a\\nb\"",
            "\"\u{e9}\"",
            "[1, 2]",
            "Some(1.0)",
            "None",
            "x",
            "1_000",
            "2.5E+3",
            "-0.0",
        ];
        const PKEYS: &[&str] = &[
            "\"A\"",
            "\"Cd\"",
            "\"p\"",
            "\"T\"",
            "\"p_start\"",
            "\"a.b\"",
            "\"1a\"",
            "A",
        ];
        const FIELDS: &[&str] = &[
            "type",
            "params",
            "start",
            "fixed",
            "doc",
            "file",
            "state_select",
            "typ",
            "r#type",
        ];
        const PATHS: &[&str] = &[
            "\"P1.outlet\"",
            "\"O2.a\"",
            "\"src.port\"",
            "\"P1\"",
            "\"Z.p\"",
            "\"P1..p\"",
            "\"P1[2].x\"",
            "\"O2.a\"",
            "\"\"",
            "\"a\\u{2e}b\"",
            "1",
            "None",
        ];
        let ws = |r: &mut Rng| if r.below(3) == 0 { r.pick(WS) } else { " " };
        let map = |r: &mut Rng, out: &mut String| {
            out.push('{');
            for i in 0..r.below(4) {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(ws(r));
                out.push_str(r.pick(PKEYS));
                out.push_str(ws(r));
                out.push(':');
                out.push_str(ws(r));
                out.push_str(r.pick(VALUES));
            }
            if r.below(4) == 0 {
                out.push(',');
            }
            out.push_str(ws(r));
            out.push('}');
        };
        let mut s = String::from("Model(\n    components: {\n");
        for _ in 0..1 + r.below(8) {
            if r.below(2) == 0 {
                // A usual entry, with usual variations.
                let k = r.below(20);
                let v = r.pick(&["1e-4", "0.8", "-2", "300.0", "true", "\"x\"", "7"]);
                s.push_str(&format!("\"C{k}\":{}(type: \"T{}\"", ws(r), k % 3));
                if r.below(2) == 0 {
                    s.push_str(&format!(", params: {{ \"a\": {v},{}\"b{k}\":{v} }}", ws(r)));
                }
                let fixed = r.below(3);
                if fixed > 0 || r.below(2) == 0 {
                    s.push_str(&format!(", start: {{ \"p\": {v}, \"T\":{}{v} }}", ws(r)));
                }
                match fixed {
                    1 => s.push_str(", fixed: [\"p\",\"T\"]"),
                    2 => s.push_str(&format!(", fixed: [{}\"T\",]", ws(r))),
                    _ => {}
                }
                if r.below(4) == 0 {
                    s.push_str(", doc: \"d\"");
                }
                s.push_str(r.pick(&["),\n", ",),\n", " )\n,"]));
                continue;
            }
            s.push_str(r.pick(KEYS));
            s.push_str(ws(r));
            s.push(':');
            s.push_str(ws(r));
            s.push('(');
            for i in 0..r.below(6) {
                if i > 0 {
                    s.push(',');
                }
                s.push_str(ws(r));
                let f = if i == 0 && r.below(3) > 0 {
                    "type"
                } else {
                    r.pick(FIELDS)
                };
                s.push_str(f);
                s.push_str(ws(r));
                s.push(':');
                s.push_str(ws(r));
                match (f, r.below(8)) {
                    (_, 0) => s.push_str(r.pick(VALUES)),
                    ("params" | "start" | "state_select", _) => map(r, &mut s),
                    ("fixed", _) => {
                        s.push('[');
                        for j in 0..r.below(3) {
                            if j > 0 {
                                s.push(',');
                            }
                            s.push_str(r.pick(PKEYS));
                        }
                        s.push(']');
                    }
                    _ => s.push_str(r.pick(&[
                        "\"GasPlenum\"",
                        "\"T\"",
                        "\"x.ron\"",
                        "\"prefer\"",
                        "\"d\\\"q\"",
                    ])),
                }
            }
            if r.below(4) == 0 {
                s.push(',');
            }
            s.push_str(ws(r));
            s.push_str("),\n");
        }
        s.push_str("    },\n    connections: [\n");
        for _ in 0..r.below(6) {
            if r.below(2) == 0 {
                let (a, b) = (r.below(20), r.below(20));
                s.push_str(&format!("[\"C{a}.p\",{}\"C{b}.n\"],\n", ws(r)));
                continue;
            }
            s.push('[');
            for j in 0..r.below(4) {
                if j > 0 {
                    s.push(',');
                }
                s.push_str(ws(r));
                s.push_str(r.pick(PATHS));
            }
            if r.below(4) == 0 {
                s.push(',');
            }
            s.push_str(ws(r));
            s.push_str("],\n");
        }
        s.push_str("    ],\n)\n");
        s
    }

    /// Small random edits: deletions, duplications and insertions of syntax pieces.
    fn mutate(r: &mut Rng, s: &str) -> String {
        const PIECES: &[&str] = &[
            "(", ")", "[", "]", "{", "}", ":", ",", "\"", "\\", "-", ".", "e", "_", "1", "a", " ",
            "\n", "type", "params", "\u{e9}", "/*", "#",
        ];
        mutate_with(r, s, PIECES)
    }

    /// Converting the common entries straight from the text changes nothing: not the syntax
    /// error, the plainness, the model (spans, capacities included) nor the diagnostics.
    #[test]
    fn fast_path_changes_nothing() {
        let mut r = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut parsed, mut fast_hits) = (0, 0);
        for i in 0..6_000 {
            let mut text = generated_like(&mut r);
            if i % 2 == 1 {
                text = mutate(&mut r, &text);
            }
            let (fast, hits) = outcome_hits(&text, true);
            assert_eq!(fast, outcome(&text, false), "{text}");
            parsed += usize::from(fast.starts_with("plain"));
            fast_hits += hits;
        }
        // Both paths must be exercised: most random entries are unusual, many are not.
        assert!(parsed > 1_000 && fast_hits > 10_000, "{parsed} {fast_hits}");
        for (model, entries) in [(GAS, 9), (THERMAL, 5)] {
            let (fast, hits) = outcome_hits(model, true);
            assert_eq!(fast, outcome(model, false));
            assert_eq!(hits, entries, "every entry takes the fast path");
        }
    }

    /// Entries as the benchmark generator writes them.
    const GAS: &str = r#"Model(
    doc: "gas_chain with 2 nodes (t2t-bench)",
    components: {
        "src": (type: "GasBoundaryPT", params: { "p": 2e5, "T": 300.0 }),
        "sink": (type: "GasBoundaryPT", params: { "p": 1e5, "T": 300.0 }),
        "O0": (type: "GasOrifice", params: { "A": 1e-4, "Cd": 0.8 }),
        "P0": (type: "GasPlenum", params: { "V": 0.01, "p_start": 183333.3, "T_start": 300.0 }, start: { "p": 183333.3, "T": 300.0 }, fixed: ["p", "T"]),
        "O1": (type: "GasOrifice", params: { "A": 1e-4, "Cd": 0.8 }),
    },
    connections: [
        ["src.port", "O0.a"],
        ["O0.b", "P0.inlet"],
        ["P0.outlet", "O1.a"],
        ["O1.b", "sink.port"],
    ],
)
"#;
    const THERMAL: &str = r#"Model(
    components: {
        "B": (type: "FixedTemperature", params: { "T": 300.0 }),
        "M0": (type: "ThermalMass", params: { "C": 1000.0 }, start: { "T": 350.0 }, fixed: ["T"]),
        "K0": (type: "ThermalConductor", params: { "G": 10.0 }),
    },
    connections: [
        ["B.port", "K0.a"],
        ["K0.b", "M0.port"],
    ],
)
"#;

    #[test]
    fn connection_paths_know_their_component() {
        let text = r#"Model(
            components: { "A": (type: "T"), "B": (type: "T"), "A": (type: "U") },
            connections: [["B.p", "A.q", "A[2].q", "Z.p", "A", "B.x[1].y"]],
        )"#;
        for stream in [false, true] {
            let (m, _) = convert_model(text, stream);
            let found: Vec<Option<u32>> =
                m.connections[0].paths.iter().map(|p| p.component).collect();
            // The duplicate `A` is not converted; an indexed head is left to the compiler.
            assert_eq!(
                found,
                [Some(1), Some(0), None, None, Some(0), Some(1)],
                "stream: {stream}"
            );
        }
    }
}
