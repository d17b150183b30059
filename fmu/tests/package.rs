//! The packaged .fmu files: contents, size, dependencies, GUID agreement, start.toml and the
//! reference results (the FMI-LS-REF one in extra/, the full one beside the FMU).

mod common;

use std::process::Command;

use common::*;
use quadform_fmi_import::driver::{simulate_cs, Experiment};
use quadform_fmi_import::{Fmu, Interface, Status};

fn entries(path: &std::path::Path) -> Vec<String> {
    let f = std::fs::File::open(path).unwrap();
    let z = zip::ZipArchive::new(f).unwrap();
    z.file_names().map(str::to_string).collect()
}

#[test]
fn archives_hold_what_spec_10_lists() {
    for (path, id) in [
        (plant_path(), "QuadPlant"),
        (formation_path(), "QuadFormation"),
    ] {
        let e = entries(&path);
        for want in [
            "modelDescription.xml".to_string(),
            format!("binaries/linux64/{id}.so"),
            "resources/start.toml".into(),
            "documentation/index.html".into(),
            "extra/org.fmi-standard.fmi-ls-ref/fmi-ls-manifest.xml".into(),
            format!("extra/org.fmi-standard.fmi-ls-ref/{id}_out.csv"),
            format!("extra/org.fmi-standard.fmi-ls-ref/{id}_in.csv"),
            format!("extra/org.fmi-standard.fmi-ls-ref/{id}_ref.opt"),
        ] {
            assert!(e.contains(&want), "{id}: {want} missing from {e:?}");
        }
        assert_eq!(e.len(), 8, "{id}: {e:?}");
        let fmu = Fmu::open(&path).unwrap();
        let d = &fmu.description;
        assert_eq!(d.fmi_version, "2.0");
        assert_eq!(d.cs_identifier.as_deref(), Some(id));
        assert_eq!(d.me_identifier.is_some(), id == "QuadPlant");
        assert!(d.can_get_and_set_state && d.can_serialize_state);
        assert_eq!(d.log_categories.len(), 11);
        let doc = std::fs::read_to_string(fmu.dir().join("documentation/index.html")).unwrap();
        assert!(doc.contains(&d.guid));
    }
}

#[test]
fn the_shared_library_needs_only_glibc_and_libgcc() {
    let fmu = plant();
    let so = fmu.binary_path(Interface::CoSimulation).unwrap();
    let out = Command::new("readelf")
        .arg("-d")
        .arg(&so)
        .output()
        .expect("readelf (binutils) is installed");
    let text = String::from_utf8_lossy(&out.stdout);
    let needed: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("(NEEDED)"))
        .filter_map(|l| l.split('[').nth(1)?.split(']').next())
        .collect();
    assert!(!needed.is_empty(), "{text}");
    for lib in &needed {
        let ok = ["libc.so", "libm.so", "libgcc_s.so", "ld-linux"]
            .iter()
            .any(|p| lib.starts_with(p));
        assert!(ok, "unexpected dependency {lib}");
    }
    // Both FMUs carry the same library.
    let f = formation();
    let a = std::fs::read(&so).unwrap();
    let b = std::fs::read(f.binary_path(Interface::CoSimulation).unwrap()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn xml_guid_is_the_one_the_binary_accepts_and_start_values_move_with_start_toml() {
    let fmu = formation();
    let seed = fmu.vr("seed").unwrap();
    // Edit resources/start.toml: new start values, same GUID.
    let start = fmu.dir().join("resources/start.toml");
    let text = std::fs::read_to_string(&start).unwrap();
    assert!(text.contains("seed = 1"));
    std::fs::write(&start, text.replace("seed = 1", "seed = 42")).unwrap();
    let mut i = fmu
        .instantiate("edited", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let mut out = [0];
    assert_eq!(i.get_integer(&[seed], &mut out), Status::Ok);
    assert_eq!(out[0], 42);
    // No start.toml: refused, naming the file (the compiled defaults would be other values
    // than the ones the FMU declares).
    std::fs::remove_file(&start).unwrap();
    let e = fmu
        .instantiate("defaults", Interface::CoSimulation, false)
        .err()
        .expect("instantiated without start.toml");
    assert!(e.to_string().contains(&start.display().to_string()), "{e}");
    // A broken start.toml is reported at instantiation.
    std::fs::write(&start, "seed = \"many\"").unwrap();
    let e = fmu
        .instantiate("broken", Interface::CoSimulation, false)
        .err()
        .unwrap();
    assert!(e.to_string().contains("start.toml"), "{e}");
}

/// A CSV with a header row: the (unquoted) names and the rows.
fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Runs the default experiment of `fmu` for `outputs` and checks every row of `rows` against
/// the run's row at the same time (to 1e-12 relative).
fn compare_with_a_run(fmu: &Fmu, id: &str, header: &[String], rows: &[Vec<f64>], what: &str) {
    let mut e = Experiment::default_for(fmu);
    e.outputs = header[1..].to_vec();
    let trace = simulate_cs(fmu, &e).unwrap();
    assert!(!rows.is_empty(), "{id}: {what} is empty");
    for r in rows {
        let k = trace
            .time
            .iter()
            .position(|t| (t - r[0]).abs() < 1e-9)
            .unwrap_or_else(|| panic!("{id} {what}: no step at t = {}", r[0]));
        assert_close(
            &trace.rows[k],
            &r[1..],
            1e-12,
            &format!("{id} {what} t = {}", r[0]),
        );
    }
    let last = rows.last().unwrap()[0];
    assert!(
        (last - trace.time.last().unwrap()).abs() < 1e-9,
        "{id} {what} ends at {last}"
    );
}

/// Oracle: a run of the packaged FMU through the importer (the reference results were computed
/// through the Rust API while packaging).
#[test]
fn the_full_reference_beside_the_fmu_equals_a_run_of_it() {
    for (fmu, id) in [(plant(), "QuadPlant"), (formation(), "QuadFormation")] {
        let text = std::fs::read_to_string(fmu_dir().join(format!("{id}_reference.csv"))).unwrap();
        let (header, rows) = parse_csv(&text);
        let outputs = fmu
            .description
            .variables
            .iter()
            .filter(|v| {
                v.causality == quadform_fmi_import::Causality::Output
                    && v.ty == quadform_fmi_import::VarType::Real
            })
            .count();
        assert_eq!(header.len(), outputs + 1, "{id}: every Real output");
        let step = fmu.description.default_experiment.step_size.unwrap();
        let stop = fmu.description.default_experiment.stop_time.unwrap();
        assert_eq!(rows.len() as f64, (stop / step).round() + 1.0, "{id}");
        compare_with_a_run(&fmu, id, &header, &rows, "full reference");
    }
}

/// Oracle: FMI-LS-REF (the Reference FMUs' layout): a manifest naming the result, at most 10
/// variables with quoted names, under 1 MB; the values are checked against a run of the FMU.
#[test]
fn the_shipped_ls_ref_result_is_small_quoted_and_equals_a_run() {
    for (fmu, id) in [
        (plant(), "QuadPlant"),
        (formation(), "QuadFormation"),
        (controller(), "QuadController"),
        (wind_fmu(), "QuadWind"),
    ] {
        let dir = fmu.dir().join("extra/org.fmi-standard.fmi-ls-ref");
        let manifest = std::fs::read_to_string(dir.join("fmi-ls-manifest.xml")).unwrap();
        let doc = roxmltree::Document::parse(&manifest).unwrap();
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "fmiReferences");
        let ns = "http://fmi-standard.org/fmi-ls-manifest";
        assert_eq!(
            root.attribute((ns, "fmi-ls-name")),
            Some("org.fmi-standard.fmi-ls-ref")
        );
        assert_eq!(
            root.attribute((ns, "fmi-ls-version")),
            Some("1.0.0-alpha.1")
        );
        let related: Vec<_> = root
            .children()
            .filter(|n| n.has_tag_name("Related"))
            .collect();
        let result = related
            .iter()
            .find(|n| n.attribute("role") == Some("result"))
            .expect("a result");
        let source = result.attribute("source").unwrap();
        assert_eq!(source, format!("{id}_out.csv"));
        for r in &related {
            assert!(dir.join(r.attribute("source").unwrap()).is_file(), "{r:?}");
        }
        let text = std::fs::read_to_string(dir.join(source)).unwrap();
        assert!(text.len() < 1 << 20, "{id}: {} bytes", text.len());
        let first = text.lines().next().unwrap();
        assert!(first.starts_with("\"time\",\""), "{first}");
        let (header, rows) = parse_csv(&text);
        assert!(header.len() - 1 <= 10 && header.len() > 2, "{header:?}");
        compare_with_a_run(&fmu, id, &header, &rows, "LS-REF result");
        // The options name the default experiment; the inputs are the inputs' start values.
        let opt = std::fs::read_to_string(dir.join(format!("{id}_ref.opt"))).unwrap();
        let stop = fmu.description.default_experiment.stop_time.unwrap();
        assert!(
            opt.lines().any(
                |l| l.starts_with("StopTime,") && l[9..].trim().parse::<f64>().unwrap() == stop
            ),
            "{opt}"
        );
        let (inputs, values) =
            parse_csv(&std::fs::read_to_string(dir.join(format!("{id}_in.csv"))).unwrap());
        assert_eq!(values.len(), 2);
        for (j, name) in inputs.iter().enumerate().skip(1) {
            // A Boolean input (QuadController's `grounded`) as 1 or 0.
            let start = match fmu.variable(name).unwrap().start.as_deref() {
                Some("true") => 1.0,
                Some("false") => 0.0,
                _ => start_real(&fmu, name),
            };
            assert_eq!(values[0][j], start, "{id}: {name}");
        }
    }
}

/// Oracle: the archive's size on disk against the project's limit (3 MB, 3·10^6 bytes), and
/// readelf's section list: no DWARF in the shipped library. Every FMU build-fmu writes.
#[test]
fn each_fmu_is_under_3_mb_and_its_library_has_no_debug_information() {
    for (path, fmu) in [
        (plant_path(), plant()),
        (formation_path(), formation()),
        (controller_path(), controller()),
        (fmu_dir().join("QuadWind.fmu"), wind_fmu()),
    ] {
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size < 3_000_000, "{}: {size} bytes", path.display());
        let so = fmu.binary_path(Interface::CoSimulation).unwrap();
        let out = Command::new("readelf")
            .arg("-S")
            .arg(&so)
            .output()
            .expect("readelf (binutils) is installed");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(".text"), "{text}");
        assert!(
            !text.contains(".debug_"),
            "{}: debug sections",
            so.display()
        );
    }
}

/// The documentation page's "in Initialization Mode" column says what each InitialUnknowns
/// entry of modelDescription.xml (read with roxmltree) lists, "every parameter" standing for
/// all parameters with initial = "exact", "nothing" for an empty list.
#[test]
fn documentation_lists_what_each_initial_unknown_depends_on() {
    for fmu in [plant(), formation(), controller(), wind_fmu()] {
        let xml = std::fs::read_to_string(fmu.dir().join("modelDescription.xml")).unwrap();
        let doc = roxmltree::Document::parse(&xml).unwrap();
        let vars: Vec<roxmltree::Node> = doc
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
            .collect();
        let name = |i: &str| {
            vars[i.parse::<usize>().unwrap() - 1]
                .attribute("name")
                .unwrap()
        };
        let parameters: std::collections::BTreeSet<&str> = vars
            .iter()
            .filter(|v| {
                v.attribute("causality") == Some("parameter")
                    && v.attribute("initial").unwrap_or("exact") == "exact"
            })
            .map(|v| v.attribute("name").unwrap())
            .collect();
        let page = std::fs::read_to_string(fmu.dir().join("documentation/index.html")).unwrap();
        let cell = |var: &str| -> String {
            let row = page
                .lines()
                .find(|l| l.starts_with(&format!("<tr><td><code>{var}</code></td>")))
                .unwrap_or_else(|| panic!("{var}: no row"));
            row.split("</td><td>").nth(8).unwrap().to_string()
        };
        let unknowns: Vec<roxmltree::Node> = doc
            .descendants()
            .find(|n| n.has_tag_name("InitialUnknowns"))
            .unwrap()
            .children()
            .filter(|n| n.has_tag_name("Unknown"))
            .collect();
        assert!(!unknowns.is_empty());
        for u in unknowns {
            let var = name(u.attribute("index").unwrap());
            let want: std::collections::BTreeSet<&str> = u
                .attribute("dependencies")
                .unwrap_or_else(|| panic!("{var}: no dependencies attribute"))
                .split_whitespace()
                .map(name)
                .collect();
            let text = cell(var);
            let mut shown = std::collections::BTreeSet::new();
            if text != "nothing" {
                for item in text.split(", ") {
                    if item == "every parameter" {
                        shown.extend(parameters.iter().copied());
                    } else {
                        shown.insert(item);
                    }
                }
            }
            assert_eq!(
                shown, want,
                "{var}: page (left) vs modelDescription (right)"
            );
        }
    }
}
