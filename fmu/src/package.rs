//! Writes .fmu archives: modelDescription.xml, `binaries/<platform>/<id>.so`,
//! resources/start.toml, documentation/index.html and, in extra/, a small reference result of
//! the default experiment in the layout of FMI-LS-REF ([`LS_REF_VERSION`], a layered-standard
//! draft, as the Reference FMUs ship it). Knows no model: each model's `package` (models/)
//! fills the [`FmuContents`].

use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

use crate::model_description::{escape, render};
use crate::runtime::FmuModel;
use crate::variables::{
    display_unit, format_real, Access, Causality, DependencyKind, Initial, ScalarValue, VarType,
    VariableTable,
};

/// Errors while packaging.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("I/O error on {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("zip error: {0}")]
    Zip(#[from] zip::result::ZipError),
    #[error("{0}")]
    Model(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> PackageError + '_ {
    move |source| PackageError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The platform folder of the binaries this crate builds (FMI 2.0 §2.3). Only linux64 can be
/// built here; the archive keeps one folder per platform, so more can be added.
pub const PLATFORM: &str = "linux64";

/// The FMI-LS-REF version whose layout extra/ follows (a draft: 1.0.0-alpha.1, the version
/// the Reference FMUs declare).
pub const LS_REF_VERSION: &str = "1.0.0-alpha.1";

/// The folder of FMI-LS-REF in the archive.
pub const LS_REF_DIR: &str = "extra/org.fmi-standard.fmi-ls-ref";

/// At most this many variables in the shipped reference result (besides time).
pub const LS_REF_MAX_VARIABLES: usize = 10;

/// The reference result shipped in [`LS_REF_DIR`]: a few outputs of the default experiment.
pub struct LsRef {
    /// The full result at every default step: a CSV with a `time` column and every output
    /// (the test artefact; only [`LsRef::variables`] of it are shipped).
    pub full_csv: String,
    /// The outputs shipped, at most [`LS_REF_MAX_VARIABLES`].
    pub variables: Vec<String>,
    /// Every how many default steps a row is shipped (the output interval over the step).
    pub stride: usize,
}

/// The inputs of the default experiment: every input at its start value, as a number (a
/// Boolean as 1 or 0, as CSV inputs carry it).
fn default_inputs(t: &VariableTable) -> Vec<(String, f64)> {
    t.vars
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| {
            let x = match &v.start {
                Some(ScalarValue::Real(x)) => *x,
                Some(ScalarValue::Integer(i)) => f64::from(*i),
                Some(ScalarValue::Boolean(b)) => f64::from(u8::from(*b)),
                Some(ScalarValue::String(_)) | None => 0.0,
            };
            (v.name.clone(), x)
        })
        .collect()
}

/// Everything that goes into one FMU.
pub struct FmuContents<'a> {
    pub table: &'a VariableTable,
    pub start_toml: String,
    /// The shared library (the one cdylib).
    pub library: &'a Path,
    /// The reference result of the default experiment.
    pub reference: LsRef,
    /// Extra lines for the documentation page (HTML).
    pub doc_notes: String,
}

/// Writes the archive at `path`, atomically: into `<name>.partial-<pid>` beside it (created
/// new, never through an existing file or link), renamed at the end, so an interrupted write
/// never leaves a broken .fmu under the final name.
pub fn write_fmu(c: &FmuContents, path: &Path) -> Result<(), PackageError> {
    let name = c.table.info.name;
    let lib = std::fs::read(c.library).map_err(io(c.library))?;
    let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(format!(".partial-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = write_archive(c, name, &lib, &tmp)
        .and_then(|()| std::fs::rename(&tmp, path).map_err(io(path)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn write_archive(c: &FmuContents, name: &str, lib: &[u8], path: &Path) -> Result<(), PackageError> {
    let _ = std::fs::remove_file(path); // a leftover of an interrupted write by this process id
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(io(path))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let xml = render(c.table);
    let doc = documentation(c);
    let r = &c.reference;
    let (out, input, options, manifest) = (
        ls_ref_result(r, name)?,
        ls_ref_inputs(c.table),
        ls_ref_options(c.table, r),
        ls_ref_manifest(name),
    );
    let entries: [(String, &[u8]); 8] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/{PLATFORM}/{name}.so"), lib),
        ("resources/start.toml".into(), c.start_toml.as_bytes()),
        ("documentation/index.html".into(), doc.as_bytes()),
        (
            format!("{LS_REF_DIR}/fmi-ls-manifest.xml"),
            manifest.as_bytes(),
        ),
        (format!("{LS_REF_DIR}/{name}_out.csv"), out.as_bytes()),
        (format!("{LS_REF_DIR}/{name}_in.csv"), input.as_bytes()),
        (format!("{LS_REF_DIR}/{name}_ref.opt"), options.as_bytes()),
    ];
    for (entry, data) in entries {
        z.start_file(entry, opts)?;
        z.write_all(data).map_err(io(path))?;
    }
    z.finish()?;
    Ok(())
}

/// A CSV header field, quoted (FMI-LS-REF results quote their variable names).
fn quoted(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// `<Model>_out.csv`: the shipped variables of the full result, every `stride`-th row.
fn ls_ref_result(r: &LsRef, name: &str) -> Result<String, PackageError> {
    if r.variables.is_empty() || r.variables.len() > LS_REF_MAX_VARIABLES || r.stride == 0 {
        return Err(PackageError::Model(format!(
            "{name}: the reference result ships 1 to {LS_REF_MAX_VARIABLES} variables every n >= 1 rows"
        )));
    }
    let mut lines = r.full_csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let mut columns = vec![0];
    for v in &r.variables {
        let Some(j) = header.iter().position(|h| h == v) else {
            return Err(PackageError::Model(format!(
                "{name}: {v} is not in the reference result"
            )));
        };
        columns.push(j);
    }
    let mut csv: Vec<String> = vec![columns
        .iter()
        .map(|&j| quoted(header[j]))
        .collect::<Vec<_>>()
        .join(",")];
    for line in lines.step_by(r.stride) {
        let fields: Vec<&str> = line.split(',').collect();
        csv.push(
            columns
                .iter()
                .map(|&j| fields.get(j).copied().unwrap_or(""))
                .collect::<Vec<_>>()
                .join(","),
        );
    }
    Ok(csv.join("\n") + "\n")
}

/// `<Model>_in.csv`: the inputs of the default experiment (held constant), at its start and
/// stop time.
fn ls_ref_inputs(t: &VariableTable) -> String {
    let inputs = default_inputs(t);
    let mut header = vec![quoted("time")];
    header.extend(inputs.iter().map(|(n, _)| quoted(n)));
    let mut csv = header.join(",") + "\n";
    for time in [t.info.default_start, t.info.default_stop] {
        let mut row = vec![csv_real(time)];
        row.extend(inputs.iter().map(|(_, v)| csv_real(*v)));
        csv.push_str(&(row.join(",") + "\n"));
    }
    csv
}

/// `<Model>_ref.opt`: the default experiment's options, in the Reference FMUs' format.
fn ls_ref_options(t: &VariableTable, r: &LsRef) -> String {
    let i = &t.info;
    format!(
        "StartTime,      {}\nStopTime,       {}\nStepSize,       {}\nRelTol,         {}\nOutputInterval, {}\n",
        csv_real(i.default_start),
        csv_real(i.default_stop),
        csv_real(i.default_step),
        csv_real(i.default_tolerance.unwrap_or(1e-4)),
        csv_real(i.default_step * r.stride as f64)
    )
}

/// fmi-ls-manifest.xml of FMI-LS-REF [`LS_REF_VERSION`].
fn ls_ref_manifest(name: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiReferences
    xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest"
    fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-ref"
    fmi-ls:fmi-ls-version="{LS_REF_VERSION}"
    fmi-ls:fmi-ls-description="Layered Standard providing information on related files included in an FMU.">
    <Related type="text/csv" source="{name}_out.csv" role="result" description="Output of the default experiment (a few outputs; the options are in {name}_ref.opt, the inputs in {name}_in.csv)"/>
    <Related type="text/csv" source="{name}_in.csv" role="other" description="Inputs of the default experiment, held constant"/>
    <Related type="text/plain" source="{name}_ref.opt" role="other" description="Options of the default experiment: start, stop, step, tolerance, output interval"/>
</fmiReferences>
"#
    )
}

/// A value in a display unit for reading: at most 9 decimals, trailing zeros dropped.
fn displayed(x: f64) -> String {
    let s = format!("{x:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// An InitialUnknowns dependency list for reading: "nothing", or the knowns by name, with
/// "every parameter" in place of a list that holds all of them.
fn initial_knowns_text(t: &VariableTable, deps: &[(usize, DependencyKind)]) -> String {
    if deps.is_empty() {
        return "nothing".into();
    }
    let is_parameter = |i: usize| {
        t.vars[i].causality == Causality::Parameter && t.vars[i].initial == Some(Initial::Exact)
    };
    let parameters = (0..t.vars.len()).filter(|&i| is_parameter(i)).count();
    let listed = deps.iter().filter(|(i, _)| is_parameter(*i)).count();
    let every = parameters > 1 && listed == parameters;
    let mut names: Vec<&str> = deps
        .iter()
        .filter(|(i, _)| !(every && is_parameter(*i)))
        .map(|(i, _)| t.vars[*i].name.as_str())
        .collect();
    if every {
        names.push("every parameter");
    }
    names.join(", ")
}

/// documentation/index.html: what the FMU is and every variable.
pub fn documentation(c: &FmuContents) -> String {
    let t = c.table;
    let mut rows = String::new();
    for (vr, v) in t.vars.iter().enumerate() {
        let display = v.unit.and_then(display_unit);
        let mut start = v.start.as_ref().map(|s| s.to_text()).unwrap_or_default();
        let mut unit = v.unit.unwrap_or("").to_string();
        if let Some((shown, factor)) = display {
            unit = format!("{unit} (displayed in {shown})");
            if let Some(x) = v.start.as_ref().and_then(|s| s.as_real()) {
                start = format!("{start} (= {} {shown})", displayed(factor * x));
            }
        }
        let depends = match &v.dependencies {
            Some(d) if d.is_empty() => "no input".to_string(),
            Some(d) => d
                .iter()
                .map(|(i, _)| t.vars[*i].name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            None => String::new(),
        };
        let at_start = v
            .initial_dependencies
            .as_ref()
            .map(|d| initial_knowns_text(t, d))
            .unwrap_or_default();
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&v.name),
            v.ty.xml_name(),
            v.causality.xml_name(),
            v.variability.xml_name(),
            escape(&unit),
            escape(&start),
            escape(&depends),
            escape(&at_start),
            escape(&v.description)
        ));
    }
    format!(
        r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{name}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:auto}}td,th{{padding:2px 6px;border-bottom:1px solid #ddd;text-align:left}}</style></head>
<body>
<h1>{name}</h1>
<p>{desc}</p>
<p>FMI 2.0, generated by quadform-fmu {version}; GUID <code>{guid}</code>.
Start values live in <code>resources/start.toml</code>, read at fmi2Instantiate (an instance
whose fmuResourceLocation does not lead to it is refused). A reference result of the default
experiment ({start} to {stop} s, step {step} s: {shipped}) is in
<code>{ls_ref}/</code>, in the layout of FMI-LS-REF {ls_version} (a layered-standard draft).
Binaries: <code>binaries/{platform}</code> only.</p>
{notes}
<h2>Variables</h2>
<p>"Depends on" is the ModelStructure's dependencies of an output or a state derivative: the
inputs and continuous states its value is computed from at a communication point or in
Continuous-Time Mode. "In Initialization Mode" is its InitialUnknowns entry: the inputs and
parameters its initial value is computed from.</p>
<table><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>depends on</th><th>in Initialization Mode</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        name = t.info.name,
        desc = escape(&t.info.description),
        version = env!("CARGO_PKG_VERSION"),
        guid = t.guid(),
        start = t.info.default_start,
        stop = t.info.default_stop,
        step = t.info.default_step,
        notes = c.doc_notes,
        shipped = escape(&c.reference.variables.join(", ")),
        ls_ref = LS_REF_DIR,
        ls_version = LS_REF_VERSION,
        platform = PLATFORM,
    )
}

/// Writes the full reference result beside an FMU built by build-fmu, `<out>/<Model>_reference.csv`
/// (a test artefact: the FMU ships only [`LsRef::variables`]), atomically.
pub fn write_full_reference(out: &Path, name: &str, r: &LsRef) -> Result<PathBuf, String> {
    let path = out.join(format!("{name}_reference.csv"));
    let tmp = out.join(format!(
        ".{name}_reference.csv.partial-{}",
        std::process::id()
    ));
    std::fs::write(&tmp, &r.full_csv)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("writing {}: {e}", path.display())
        })?;
    Ok(path)
}

/// Writes `<out>/<Model>.fmu` and the full reference result beside it
/// ([`write_full_reference`]), creating `out`.
pub fn write_into(out: &Path, contents: &FmuContents) -> Result<PathBuf, String> {
    let name = contents.table.info.name;
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    write_full_reference(out, name, &contents.reference)?;
    let path = out.join(format!("{name}.fmu"));
    write_fmu(contents, &path).map_err(|e| e.to_string())?;
    Ok(path)
}

/// The default experiment of `table` run on `model` through the Rust API (Co-Simulation
/// semantics): every Real output at every communication point, as CSV with a `time` column.
pub fn default_experiment_csv(
    table: &VariableTable,
    model: &mut dyn FmuModel,
) -> Result<String, String> {
    let info = &table.info;
    let outputs: Vec<(&str, u32)> = table
        .vars
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .filter_map(|v| match v.access {
            Access::Model(id) => Some((v.name.as_str(), id)),
            _ => None,
        })
        .collect();
    let mut csv = String::from("time");
    for (n, _) in &outputs {
        csv.push(',');
        csv.push_str(n);
    }
    csv.push('\n');
    let n = ((info.default_stop - info.default_start) / info.default_step).round() as u64;
    for k in 0..=n {
        let time = info.default_start + k as f64 * info.default_step;
        if k > 0 {
            model.step_to(time).map_err(|d| d.message)?;
        }
        csv.push_str(&csv_real(time));
        for (_, id) in &outputs {
            csv.push(',');
            csv.push_str(&csv_real(model.get_real(*id)));
        }
        csv.push('\n');
    }
    Ok(csv)
}

/// Shortest round-trip CSV number (`1.0`, `0.468`, `1e-20`).
pub fn csv_real(v: f64) -> String {
    format_real(v)
}
