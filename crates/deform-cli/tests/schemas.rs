//! `deform schema COMMAND` matches the committed `docs/schemas/deform/COMMAND.json`, and what
//! each command prints with `--json` is valid under its schema (objects closed: no key the
//! schema does not name, every required key present, every value of its type). The outputs
//! come from a simulated server over real shared memory (`mesh_worker::testing`).
//! After an intended change of an output type: `BLESS=1 cargo test -p deform-cli --test schemas`.
use std::process::Command;

use mesh_worker::scene::ring_snapshot;
use mesh_worker::testing::{SimulatedServer, SimulatedServerParameters};
use serde_json::Value;
use test_support::{run, stdout_ok};

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");
const COMMANDS: &[&str] = &["beam", "topics", "stats", "record", "replay", "info"];

fn schema(command: &str) -> Value {
    serde_json::from_str(&stdout_ok(&run(DEFORM, &["schema", command]))).unwrap()
}

/// What is wrong with `v` under `schema` (a subset of JSON Schema: `$ref` into `$defs`,
/// `anyOf` / `oneOf`, `type`, `properties`, `required`, `additionalProperties`, `items`,
/// `minItems` / `maxItems`, `minimum`, `enum`, `const`). Objects with `properties` are closed
/// unless `additionalProperties` says otherwise.
fn check(root: &Value, schema: &Value, v: &Value, at: &str, errs: &mut Vec<String>) {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.strip_prefix("#/$defs/").expect("a local $ref");
        check(root, &root["$defs"][name], v, at, errs);
        return;
    }
    for key in ["anyOf", "oneOf"] {
        if let Some(alts) = schema.get(key).and_then(Value::as_array) {
            let ok = alts
                .iter()
                .filter(|s| {
                    let mut e = Vec::new();
                    check(root, s, v, at, &mut e);
                    e.is_empty()
                })
                .count();
            if ok == 0 || (key == "oneOf" && ok > 1) {
                errs.push(format!("{at}: {v} matches {ok} of the {key} alternatives"));
            }
        }
    }
    if let Some(t) = schema.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => vec![],
        };
        let is = |t: &str| match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "number" => v.is_number(),
            "integer" => v.is_u64() || v.is_i64(),
            "boolean" => v.is_boolean(),
            "null" => v.is_null(),
            _ => false,
        };
        if !types.iter().any(|t| is(t)) {
            errs.push(format!("{at}: {v} is not of type {t}"));
            return;
        }
    }
    if let Some(values) = schema.get("enum").and_then(Value::as_array)
        && !values.contains(v)
    {
        errs.push(format!("{at}: {v} is not one of {values:?}"));
    }
    if let Some(c) = schema.get("const")
        && c != v
    {
        errs.push(format!("{at}: {v} is not {c}"));
    }
    if let (Some(min), Some(x)) = (schema.get("minimum").and_then(Value::as_f64), v.as_f64())
        && x < min
    {
        errs.push(format!("{at}: {x} < minimum {min}"));
    }
    if let Some(obj) = v.as_object() {
        let props = schema.get("properties").and_then(Value::as_object);
        for req in schema
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let req = req.as_str().unwrap();
            if !obj.contains_key(req) {
                errs.push(format!("{at}: required key {req:?} missing"));
            }
        }
        for (k, x) in obj {
            let here = format!("{at}.{k}");
            match (
                props.and_then(|p| p.get(k)),
                schema.get("additionalProperties"),
            ) {
                (Some(s), _) => check(root, s, x, &here, errs),
                (None, Some(s)) if s.is_object() => check(root, s, x, &here, errs),
                (None, Some(Value::Bool(true))) => {}
                (None, _) if props.is_some() || schema.get("additionalProperties").is_some() => {
                    errs.push(format!("{here}: a key the schema does not name"));
                }
                (None, _) => {}
            }
        }
    }
    if let Some(items) = v.as_array() {
        if let Some(s) = schema.get("items") {
            for (i, x) in items.iter().enumerate() {
                check(root, s, x, &format!("{at}[{i}]"), errs);
            }
        }
        let n = items.len() as u64;
        if schema
            .get("minItems")
            .and_then(Value::as_u64)
            .is_some_and(|m| n < m)
            || schema
                .get("maxItems")
                .and_then(Value::as_u64)
                .is_some_and(|m| n > m)
        {
            errs.push(format!("{at}: {n} items, outside minItems/maxItems"));
        }
    }
}

fn assert_valid(command: &str, output: &str) {
    let schema = schema(command);
    let v: Value = serde_json::from_str(output.trim())
        .unwrap_or_else(|e| panic!("{command} --json is not JSON ({e}): {output}"));
    let mut errs = Vec::new();
    check(&schema, &schema, &v, command, &mut errs);
    assert!(
        errs.is_empty(),
        "{command} --json: {}\n{output}",
        errs.join("\n")
    );
}

#[test]
fn the_validator_refuses_what_it_should() {
    let schema: Value = serde_json::from_str(
        r##"{"type":"object","properties":{"a":{"type":"integer","minimum":0},"b":{"anyOf":[{"$ref":"#/$defs/B"},{"type":"null"}]}},"required":["a"],"$defs":{"B":{"type":"object","properties":{"c":{"type":"string"}},"required":["c"]}}}"##,
    )
    .unwrap();
    let errors = |text: &str| {
        let mut e = Vec::new();
        check(
            &schema,
            &schema,
            &serde_json::from_str(text).unwrap(),
            "x",
            &mut e,
        );
        e.len()
    };
    assert_eq!(errors(r#"{"a":1,"b":null}"#), 0);
    assert_eq!(errors(r#"{"a":1,"b":{"c":"s"}}"#), 0);
    assert_eq!(errors(r#"{"b":null}"#), 1, "required");
    assert_eq!(errors(r#"{"a":-1}"#), 1, "minimum");
    assert_eq!(errors(r#"{"a":1.5}"#), 1, "integer");
    assert_eq!(errors(r#"{"a":1,"z":0}"#), 1, "closed");
    assert_eq!(errors(r#"{"a":1,"b":{"c":3}}"#), 1, "anyOf");
}

#[test]
fn the_committed_schemas_are_what_deform_schema_prints() {
    let snapshots: Vec<(String, String)> = COMMANDS
        .iter()
        .map(|c| {
            let text = stdout_ok(&run(DEFORM, &["schema", c]));
            (format!("{c}.json"), text)
        })
        .collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/schemas/deform");
    test_support::snapshot::assert_snapshots(&dir, &snapshots);
}

#[test]
fn every_json_output_is_valid_under_its_schema() {
    // beam: no shared memory
    let beam = stdout_ok(&run(
        DEFORM,
        &[
            "beam",
            "--inner-radius",
            "0.045",
            "--outer-radius",
            "0.055",
            "--span-rad",
            "1.5",
            "--youngs-pa",
            "3e6",
            "--poisson",
            "0.47",
            "--radial",
            "1",
            "--json",
        ],
    ));
    assert_valid("beam", &beam);
    // the inspectors against a simulated server
    let names = test_support::unique_names("schemas", "ring");
    let server = SimulatedServer::start(SimulatedServerParameters::new(
        names.clone(),
        ring_snapshot(16, 6).unwrap(),
    ))
    .unwrap();
    let ns = ["--prefix", names.prefix(), "--scene-name", names.scene()];
    let topics = stdout_ok(&run(
        DEFORM,
        &["topics", "--prefix", names.prefix(), "--json"],
    ));
    assert!(topics.contains("anchors"), "{topics}");
    assert_valid("topics", &topics);
    let mut args = vec!["stats", "anchors", "--duration-s", "0.3", "--json"];
    args.extend(ns);
    assert_valid("stats", &stdout_ok(&run(DEFORM, &args)));
    let dir = std::env::temp_dir().join(format!("deform-schemas-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("s.mcap");
    let file_arg = file.to_str().unwrap();
    let mut args = vec!["record", "-o", file_arg, "--duration-s", "0.5", "--json"];
    args.extend(ns);
    let record = stdout_ok(&run(DEFORM, &args));
    assert_valid("record", record.lines().last().unwrap());
    drop(server);
    let info = stdout_ok(&run(DEFORM, &["info", file_arg, "--json"]));
    assert!(info.contains("\"scene\":{"), "{info}");
    assert_valid("info", &info);
    let other = test_support::unique_names("schemas-replay", "ring");
    let out = Command::new(DEFORM)
        .args([
            "replay",
            file_arg,
            "--speed",
            "0",
            "--lead-s",
            "0",
            "--linger-s",
            "0",
        ])
        .args(["--prefix", other.prefix(), "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_valid(
        "replay",
        String::from_utf8_lossy(&out.stdout).lines().last().unwrap(),
    );
    let _ = std::fs::remove_dir_all(&dir);
}
