//! `deploy/` stays in step with what gaitplan serves and reads: the
//! manifests' probes, ports and environment variables, the Dockerfile's
//! build steps and the documented ones, and `gaitplan batch`'s shards.

use clap::{Args, FromArgMatches};
use serde_yaml::Value;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Every YAML document of a file.
fn documents(path: &str) -> Vec<Value> {
    let text = read(path);
    serde_yaml::Deserializer::from_str(&text)
        .map(|d| serde::Deserialize::deserialize(d).unwrap_or_else(|e| panic!("{path}: {e}")))
        .filter(|v: &Value| !v.is_null())
        .collect()
}

fn document(path: &str) -> Value {
    let mut docs = documents(path);
    assert_eq!(docs.len(), 1, "{path}: one document");
    docs.remove(0)
}

fn of_kind(docs: &[Value], kind: &str) -> Value {
    let found: Vec<&Value> = docs.iter().filter(|d| d["kind"] == kind).collect();
    assert_eq!(found.len(), 1, "one {kind}");
    found[0].clone()
}

fn s(v: &Value) -> &str {
    v.as_str().unwrap_or_else(|| panic!("not a string: {v:?}"))
}

fn int(v: &Value) -> u64 {
    v.as_u64()
        .unwrap_or_else(|| panic!("not an integer: {v:?}"))
}

/// `(env var, (long flag, whether it takes a value))` of every argument of a clap `Args`.
fn env_flags<A: Args>() -> BTreeMap<String, (String, bool)> {
    A::augment_args(clap::Command::new("x"))
        .get_arguments()
        .filter_map(|a| {
            let env = a.get_env()?.to_str()?.to_string();
            let takes_value = a.get_action().takes_values();
            Some((env, (a.get_long()?.to_string(), takes_value)))
        })
        .collect()
}

/// Parses `env` as `A` would read it from the environment, by its flags
/// (the same parsers; a switch's env value is read as clap's boolish
/// values); fails on a name `A` does not read.
fn parse_env<A: Args + FromArgMatches>(env: &[(String, String)], extra: &[&str]) -> A {
    let flags = env_flags::<A>();
    let mut argv = vec!["x".to_string()];
    for (name, value) in env {
        let (flag, takes_value) = flags
            .get(name)
            .unwrap_or_else(|| panic!("{name} is read by no flag (known: {flags:?})"));
        if *takes_value {
            argv.push(format!("--{flag}={value}"));
        } else {
            match value.to_ascii_lowercase().as_str() {
                "true" | "1" | "yes" | "on" | "y" => argv.push(format!("--{flag}")),
                "false" | "0" | "no" | "off" | "n" => {}
                other => panic!("{name}={other} is not a boolean"),
            }
        }
    }
    argv.extend(extra.iter().map(|s| s.to_string()));
    let matches = A::augment_args(clap::Command::new("x"))
        .try_get_matches_from(&argv)
        .unwrap_or_else(|e| panic!("{argv:?}: {e}"));
    A::from_arg_matches(&matches).unwrap()
}

/// A container's `env` as (name, value); every entry has a literal value.
fn container_env(c: &Value) -> Vec<(String, String)> {
    c["env"]
        .as_sequence()
        .map(|env| {
            env.iter()
                .map(|e| (s(&e["name"]).to_string(), s(&e["value"]).to_string()))
                .collect()
        })
        .unwrap_or_default()
}

fn port_of(addr: &str) -> u64 {
    addr.rsplit_once(':').unwrap().1.parse().unwrap()
}

/// The Deployment's container.
fn deployment() -> (Value, Value) {
    let d = document("deploy/k8s/deployment.yaml");
    assert_eq!(d["kind"], "Deployment");
    let containers = d["spec"]["template"]["spec"]["containers"]
        .as_sequence()
        .unwrap()
        .clone();
    assert_eq!(containers.len(), 1);
    (d, containers[0].clone())
}

fn container_port(c: &Value, name: &str) -> u64 {
    let ports = c["ports"].as_sequence().unwrap();
    let p = ports
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no container port {name}"));
    int(&p["containerPort"])
}

#[test]
fn the_deployment_reads_only_server_settings_and_probes_what_it_serves() {
    let (d, c) = deployment();
    let env = container_env(&c);
    let config: gaitplan::service::server::Config = parse_env(&env, &[]);

    // Listens on every interface, on the container ports.
    assert!(config.http.starts_with("0.0.0.0:"), "{}", config.http);
    assert!(config.grpc.starts_with("0.0.0.0:"), "{}", config.grpc);
    assert_eq!(port_of(&config.http), container_port(&c, "http"));
    assert_eq!(port_of(&config.grpc), container_port(&c, "grpc"));
    assert_eq!(c["args"], serde_yaml::from_str::<Value>("[serve]").unwrap());

    // The kubelet waits out the shutdown delay and the drain.
    let grace = int(&d["spec"]["template"]["spec"]["terminationGracePeriodSeconds"]);
    let drain = config.shutdown_delay + config.drain_timeout;
    assert!(
        grace as f64 >= drain.as_secs_f64() + 5.0,
        "terminationGracePeriodSeconds {grace} vs shutdown delay + drain {drain:?}"
    );

    // Probes: readiness /readyz, liveness /healthz, on the HTTP port.
    let probe = |name: &str| {
        let p = &c[name]["httpGet"];
        assert_eq!(p["port"], "http", "{name}");
        s(&p["path"]).to_string()
    };
    assert_eq!(probe("readinessProbe"), "/readyz");
    assert_eq!(probe("livenessProbe"), "/healthz");
    assert_eq!(probe("startupProbe"), "/healthz");

    // Resources and hardening.
    for kind in ["requests", "limits"] {
        for r in ["cpu", "memory"] {
            assert!(c["resources"][kind][r].as_str().is_some(), "{kind}.{r}");
        }
    }
    let sc = &c["securityContext"];
    assert_eq!(sc["allowPrivilegeEscalation"], false);
    assert_eq!(sc["readOnlyRootFilesystem"], true);
    assert_eq!(sc["runAsNonRoot"], true);
    assert_eq!(
        sc["capabilities"]["drop"],
        serde_yaml::from_str::<Value>("[ALL]").unwrap()
    );
    let pod_sc = &d["spec"]["template"]["spec"]["securityContext"];
    assert_eq!(pod_sc["runAsNonRoot"], true);
    assert_eq!(int(&pod_sc["runAsUser"]), dockerfile_user());

    // Labels: the selector picks the template's pods.
    let selector = d["spec"]["selector"]["matchLabels"].as_mapping().unwrap();
    for (k, v) in selector {
        assert_eq!(&d["spec"]["template"]["metadata"]["labels"][k], v);
    }

    // Every probe path answers 200 on a server run with this configuration.
    let mut local = config.clone();
    local.http = "127.0.0.1:0".into();
    local.grpc = "127.0.0.1:0".into();
    let paths = [probe("readinessProbe"), probe("livenessProbe")];
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async move {
        let server = gaitplan::service::server::Server::bind(local)
            .await
            .unwrap();
        let http = server.http_addr().unwrap();
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let done = tokio::spawn(server.run(async {
            let _ = stopped.await;
        }));
        let client = reqwest::Client::new();
        for path in paths {
            let r = client
                .get(format!("http://{http}{path}"))
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 200, "{path}");
        }
        let _ = stop.send(());
        done.await.unwrap().unwrap();
    });
}

#[test]
fn the_services_expose_the_container_ports_with_their_protocols() {
    let (d, c) = deployment();
    let labels = &d["spec"]["template"]["metadata"]["labels"];
    let service = document("deploy/k8s/service.yaml");
    let headless = document("deploy/k8s/service-grpc-headless.yaml");
    assert_eq!(service["kind"], "Service");
    assert_eq!(headless["kind"], "Service");
    assert_eq!(headless["spec"]["clusterIP"], "None");
    assert!(service["spec"]["clusterIP"].is_null());

    let expected = [("http", "http"), ("grpc", "kubernetes.io/h2c")];
    for (svc, names) in [
        (&service, &["http", "grpc"][..]),
        (&headless, &["grpc"][..]),
    ] {
        for (k, v) in svc["spec"]["selector"].as_mapping().unwrap() {
            assert_eq!(&labels[k], v, "{}", s(&svc["metadata"]["name"]));
        }
        let ports = svc["spec"]["ports"].as_sequence().unwrap();
        let got: Vec<&str> = ports.iter().map(|p| s(&p["name"])).collect();
        assert_eq!(got, names);
        for p in ports {
            let name = s(&p["name"]);
            assert_eq!(p["targetPort"], name);
            assert_eq!(int(&p["port"]), container_port(&c, name));
            let proto = expected.iter().find(|(n, _)| *n == name).unwrap().1;
            assert_eq!(p["appProtocol"], proto, "{name}");
        }
    }
    // The README's client example names the headless Service and its port.
    let readme = read("deploy/README.md");
    let target = format!(
        "dns:///{}:{}",
        s(&headless["metadata"]["name"]),
        container_port(&c, "grpc")
    );
    assert!(readme.contains(&target), "deploy/README.md names {target}");
}

#[test]
fn the_autoscaler_and_the_disruption_budget_name_the_deployment() {
    let (d, _) = deployment();
    let hpa = document("deploy/k8s/hpa.yaml");
    assert_eq!(hpa["spec"]["scaleTargetRef"]["kind"], "Deployment");
    assert_eq!(hpa["spec"]["scaleTargetRef"]["name"], d["metadata"]["name"]);
    let metric = &hpa["spec"]["metrics"][0];
    assert_eq!(metric["resource"]["name"], "cpu");
    assert!(int(&hpa["spec"]["minReplicas"]) >= 2);
    let pdb = document("deploy/k8s/pdb.yaml");
    assert_eq!(pdb["kind"], "PodDisruptionBudget");
    assert!(int(&pdb["spec"]["minAvailable"]) < int(&hpa["spec"]["minReplicas"]));
    for (k, v) in pdb["spec"]["selector"]["matchLabels"].as_mapping().unwrap() {
        assert_eq!(&d["spec"]["template"]["metadata"]["labels"][k], v);
    }
}

#[test]
fn the_kustomization_lists_every_service_manifest_but_the_job() {
    let k = document("deploy/k8s/kustomization.yaml");
    let mut listed: Vec<String> = k["resources"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|r| s(r).to_string())
        .collect();
    listed.sort();
    let mut files: Vec<String> = std::fs::read_dir("deploy/k8s")
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|f| f.ends_with(".yaml"))
        .filter(|f| {
            !["kustomization.yaml", "batch-job.yaml", "design-job.yaml"].contains(&f.as_str())
        })
        .collect();
    files.sort();
    assert_eq!(listed, files);
    // The image the kustomization sets is the crate's version.
    assert_eq!(k["images"][0]["name"], "gaitplan");
    assert_eq!(k["images"][0]["newTag"], env!("CARGO_PKG_VERSION"));
}

/// `(instruction, rest)` of every Dockerfile line, continuations joined.
fn dockerfile() -> Vec<(String, String)> {
    let text = read("deploy/Dockerfile");
    let mut out = Vec::new();
    let mut current = String::new();
    for line in text.lines() {
        let t = line.trim();
        if current.is_empty() && (t.is_empty() || t.starts_with('#')) {
            continue;
        }
        current.push_str(t.trim_end_matches('\\').trim());
        current.push(' ');
        if !t.ends_with('\\') {
            let (ins, rest) = current.trim().split_once(' ').unwrap();
            out.push((ins.to_string(), rest.trim().to_string()));
            current.clear();
        }
    }
    out
}

fn dockerfile_runtime_stage() -> Vec<(String, String)> {
    let all = dockerfile();
    let last = all.iter().rposition(|(i, _)| i == "FROM").unwrap();
    all[last..].to_vec()
}

fn instruction(stage: &[(String, String)], name: &str) -> String {
    let found: Vec<&String> = stage
        .iter()
        .filter(|(i, _)| i == name)
        .map(|(_, r)| r)
        .collect();
    assert_eq!(found.len(), 1, "one {name}");
    found[0].clone()
}

fn dockerfile_user() -> u64 {
    let user = instruction(&dockerfile_runtime_stage(), "USER");
    user.split(':').next().unwrap().parse().unwrap()
}

#[test]
fn the_image_listens_where_it_exposes_and_runs_serve_as_non_root() {
    let stage = dockerfile_runtime_stage();
    assert_eq!(instruction(&stage, "FROM"), "scratch");
    assert_ne!(dockerfile_user(), 0);
    let env: Vec<(String, String)> = instruction(&stage, "ENV")
        .split_whitespace()
        .map(|kv| {
            let (k, v) = kv.split_once('=').unwrap();
            (k.to_string(), v.to_string())
        })
        .collect();
    let config: gaitplan::service::server::Config = parse_env(&env, &[]);
    let exposed: Vec<u64> = instruction(&stage, "EXPOSE")
        .split_whitespace()
        .map(|p| p.parse().unwrap())
        .collect();
    assert_eq!(exposed, [port_of(&config.http), port_of(&config.grpc)]);
    assert!(config.http.starts_with("0.0.0.0:") && config.grpc.starts_with("0.0.0.0:"));
    assert_eq!(
        instruction(&stage, "ENTRYPOINT"),
        r#"["/usr/local/bin/gaitplan"]"#
    );
    assert_eq!(instruction(&stage, "CMD"), r#"["serve"]"#);
    let health = instruction(&stage, "HEALTHCHECK");
    assert!(
        health.contains(r#"CMD ["/usr/local/bin/gaitplan", "probe", "--path", "/readyz"]"#),
        "{health}"
    );

    // compose.yaml runs the same image, command, ports, user and check.
    let compose = document("deploy/compose.yaml");
    let svc = &compose["services"]["gaitplan"];
    assert_eq!(svc["build"]["dockerfile"], "deploy/Dockerfile");
    assert_eq!(
        svc["image"],
        format!("gaitplan:{}", env!("CARGO_PKG_VERSION")).as_str()
    );
    assert_eq!(
        svc["command"],
        serde_yaml::from_str::<Value>("[serve]").unwrap()
    );
    assert_eq!(svc["read_only"], true);
    assert_eq!(
        s(&svc["user"]),
        instruction(&stage, "USER"),
        "compose user = Dockerfile USER"
    );
    let compose_env: Vec<(String, String)> = svc["environment"]
        .as_mapping()
        .unwrap()
        .iter()
        .map(|(k, v)| (s(k).to_string(), s(v).to_string()))
        .collect();
    let compose_config: gaitplan::service::server::Config = parse_env(&compose_env, &[]);
    let ports: Vec<String> = svc["ports"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|p| s(p).to_string())
        .collect();
    assert_eq!(
        ports,
        [
            format!("{0}:{0}", port_of(&compose_config.http)),
            format!("{0}:{0}", port_of(&compose_config.grpc))
        ]
    );
    let test: Vec<&str> = svc["healthcheck"]["test"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(s)
        .collect();
    assert_eq!(
        test,
        [
            "CMD",
            "/usr/local/bin/gaitplan",
            "probe",
            "--path",
            "/readyz"
        ]
    );
}

/// The `cargo …` commands of a shell text, one per line, in order.
fn cargo_commands(text: &str) -> Vec<String> {
    text.split(['\n', '&', ';'])
        .map(str::trim)
        .filter(|l| l.starts_with("cargo "))
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect()
}

/// The fenced `sh` blocks of a Markdown section (up to the next `## `).
fn section_code(markdown: &str, heading: &str) -> String {
    let start = markdown
        .find(heading)
        .unwrap_or_else(|| panic!("no section {heading:?}"));
    let rest = &markdown[start + heading.len()..];
    let end = rest.find("\n## ").unwrap_or(rest.len());
    let mut code = String::new();
    let mut inside = false;
    for line in rest[..end].lines() {
        if line.starts_with("```") {
            inside = !inside;
        } else if inside {
            code.push_str(line);
            code.push('\n');
        }
    }
    code
}

#[test]
fn the_dockerfile_builds_as_the_readme_says() {
    let docker: Vec<String> = dockerfile()
        .iter()
        .filter(|(i, _)| i == "RUN")
        .flat_map(|(_, r)| cargo_commands(r))
        .collect();
    let readme = read("deploy/README.md");
    let documented = cargo_commands(&section_code(&readme, "## Build"));
    assert!(
        !documented.is_empty(),
        "deploy/README.md ## Build has a cargo command"
    );
    // Both the dependency layer and the final build run the documented build.
    assert_eq!(docker.len(), 2, "{docker:?}");
    for d in &docker {
        assert_eq!(
            std::slice::from_ref(d),
            &documented[..],
            "deploy/Dockerfile vs deploy/README.md ## Build"
        );
    }
    // The CI image is built from the same command's binary (plus the gRPC client).
    let check = cargo_commands(&read("deploy/container-check.sh"));
    assert_eq!(check.len(), 1, "{check:?}");
    assert!(
        check[0].starts_with(&documented[0]),
        "container-check.sh builds {:?}, the README {:?}",
        check[0],
        documented[0]
    );
    // The runtime files come from the same script in both.
    assert!(dockerfile()
        .iter()
        .any(|(i, r)| i == "RUN" && r == "deploy/rootfs.sh target/release/gaitplan /rootfs"));
    assert!(read("deploy/container-check.sh").contains("deploy/rootfs.sh \"$binary\""));
    // The documented image build names this Dockerfile and the crate's version.
    let image = section_code(&readme, "## Build");
    let tag = format!("-t gaitplan:{} .", env!("CARGO_PKG_VERSION"));
    assert!(
        image.contains(&format!("build -f deploy/Dockerfile {tag}")),
        "deploy/README.md ## Build: `… build -f deploy/Dockerfile {tag}`"
    );
}

#[test]
fn the_batch_job_runs_one_shard_per_index() {
    let docs = documents("deploy/k8s/batch-job.yaml");
    let job = of_kind(&docs, "Job");
    let spec = &job["spec"];
    assert_eq!(spec["completionMode"], "Indexed");
    let pod = &spec["template"]["spec"];
    let c = &pod["containers"][0];
    let env = container_env(c);
    let args: Vec<String> = c["args"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|a| s(a).replace("$(JOB_COMPLETION_INDEX)", "3"))
        .collect();
    assert_eq!(args[0], "batch");
    let extra: Vec<&str> = args[1..].iter().map(String::as_str).collect();
    let batch: gaitplan::cli::batch::Args = parse_env(&env, &extra);
    assert_eq!(batch.shards.get() as u64, int(&spec["completions"]));
    assert_eq!(batch.shard, 3);
    assert_eq!(batch.output, "/results/results-3.ndjson");
    // Input and output are on the mounted volumes (the root is read-only).
    let mounts: Vec<&str> = c["volumeMounts"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|m| s(&m["mountPath"]))
        .collect();
    assert!(mounts.iter().any(|m| batch.input.starts_with(m)));
    assert!(mounts.iter().any(|m| batch.output.starts_with(m)));
    assert_eq!(c["securityContext"]["readOnlyRootFilesystem"], true);
    // The example sweep is answerable.
    let sweep = of_kind(&docs, "ConfigMap");
    let text = s(&sweep["data"]["sweep.ndjson"]);
    let (_, out, _) = run_batch(text, &["--op", "evaluate"]);
    assert_eq!(out.lines().count(), text.lines().count());
    assert!(!out.contains("\"error\""), "{out}");
}

#[test]
fn the_design_job_runs_one_candidate_shard_per_index_and_its_shards_merge() {
    let docs = documents("deploy/k8s/design-job.yaml");
    let job = of_kind(&docs, "Job");
    let spec = &job["spec"];
    assert_eq!(spec["completionMode"], "Indexed");
    let c = &spec["template"]["spec"]["containers"][0];
    let args: Vec<String> = c["args"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|a| s(a).replace("$(JOB_COMPLETION_INDEX)", "3"))
        .collect();
    assert_eq!(args[0], "design");
    let extra: Vec<&str> = args[1..].iter().map(String::as_str).collect();
    let design: gaitplan::cli::design::Args = parse_env(&container_env(c), &extra);
    let shards = design.shards.get();
    assert_eq!(shards as u64, int(&spec["completions"]));
    assert_eq!(design.shard, 3);
    assert_eq!(design.output, "/results/design-3.json");
    let mounts: Vec<&str> = c["volumeMounts"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|m| s(&m["mountPath"]))
        .collect();
    let input = design.input.as_deref().unwrap();
    assert!(mounts.iter().any(|m| input.starts_with(m)));
    assert!(mounts.iter().any(|m| design.output.starts_with(m)));
    assert_eq!(c["securityContext"]["readOnlyRootFilesystem"], true);
    // The shared volume is batch-job.yaml's claim.
    let volumes = spec["template"]["spec"]["volumes"].as_sequence().unwrap();
    let claim = volumes
        .iter()
        .find_map(|v| v["persistentVolumeClaim"]["claimName"].as_str())
        .unwrap();
    let batch = documents("deploy/k8s/batch-job.yaml");
    assert_eq!(
        s(&of_kind(&batch, "PersistentVolumeClaim")["metadata"]["name"]),
        claim
    );
    // The example design, run as the pods run it and merged, is one run's answer.
    let dir = tempdir();
    let request = dir.join("design.json");
    let config = of_kind(&docs, "ConfigMap");
    std::fs::write(&request, s(&config["data"]["design.json"])).unwrap();
    let design = |args: &[String]| {
        let out = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
            .arg("design")
            .args(args)
            .env_remove("GAITPLAN_SHARD")
            .env_remove("GAITPLAN_SHARDS")
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}");
        String::from_utf8(out.stdout).unwrap()
    };
    let request = request.to_str().unwrap().to_string();
    let mut files = Vec::new();
    for i in 0..shards {
        let out = dir
            .join(format!("design-{i}.json"))
            .to_str()
            .unwrap()
            .to_string();
        design(&[
            format!("--input={request}"),
            format!("--output={out}"),
            format!("--shard={i}"),
            format!("--shards={shards}"),
        ]);
        files.push(out);
    }
    let mut args = vec!["--merge".to_string()];
    args.extend(files);
    let merged = design(&args);
    let whole = design(&[format!("--input={request}")]);
    assert_eq!(merged, whole);
    assert!(whole.contains("\"recommended\""));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `gaitplan batch` on `input` to a file; returns (exit code, output, stderr).
fn run_batch(input: &str, args: &[&str]) -> (i32, String, String) {
    let dir = tempdir();
    let input_path = dir.join("sweep.ndjson");
    let output_path = dir.join("results.ndjson");
    std::fs::write(&input_path, input).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .arg("batch")
        .arg("--input")
        .arg(&input_path)
        .arg("--output")
        .arg(&output_path)
        .args(args)
        .env_remove("GAITPLAN_SHARD")
        .env_remove("GAITPLAN_SHARDS")
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let code = out.status.code().unwrap();
    let results = std::fs::read_to_string(&output_path).unwrap_or_default();
    assert!(
        !Path::new(&format!("{}.part", output_path.display())).exists(),
        "the partial file is renamed or absent"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    (code, results, String::from_utf8(out.stderr).unwrap())
}

fn tempdir() -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "gaitplan-deploy-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// 40 evaluate requests, 5 of them bad, and two blank lines.
fn sweep() -> (String, Vec<Option<&'static str>>) {
    let mut lines = Vec::new();
    let mut expected = Vec::new();
    for i in 0..40 {
        let (line, error) = match i {
            3 => (
                "{\"hip\": {\"x_sd\": 0.12".to_string(),
                Some("invalid_json"),
            ),
            11 => (
                r#"{"hip": {"x_sd": 0.12}}"#.to_string(),
                Some("invalid_field"),
            ),
            19 => (
                r#"{"hip": {"x_sd": 0.12, "x_ed": 0.33}, "nope": 1}"#.to_string(),
                Some("invalid_field"),
            ),
            27 => (
                r#"{"preset": "no-such-preset", "hip": {"x_sd": 0.12, "x_ed": 0.33}}"#.to_string(),
                Some("invalid_field"),
            ),
            35 => ("[1, 2, 3]".to_string(), Some("invalid_field")),
            _ => {
                let x_sd = 0.08 + 0.002 * i as f64;
                let x_ed = 0.30 + 0.001 * i as f64;
                let preset = if i % 2 == 0 {
                    "paper-fig7"
                } else {
                    "paper-fig8"
                };
                (
                    format!(
                        r#"{{"preset": "{preset}", "hip": {{"x_sd": {x_sd}, "x_ed": {x_ed}}}}}"#
                    ),
                    None,
                )
            }
        };
        lines.push(line);
        expected.push(error);
        if i == 7 || i == 30 {
            lines.push("   ".into());
        }
    }
    (lines.join("\n") + "\n", expected)
}

#[test]
fn a_sweep_in_shards_answers_as_one_run_in_order_with_bad_lines_reported() {
    let (input, expected) = sweep();
    let (code, whole, stderr) = run_batch(&input, &[]);
    assert_eq!(code, 0, "{stderr}");
    let answers: Vec<serde_json::Value> = whole
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(answers.len(), expected.len());

    // Each answer is the library's answer to its own line, in order.
    let requests: Vec<&str> = input.lines().filter(|l| !l.trim().is_empty()).collect();
    for ((request, answer), error) in requests.iter().zip(&answers).zip(&expected) {
        match error {
            Some(code) => assert_eq!(answer["error"]["code"], *code, "{request}"),
            None => {
                let own = gaitplan::api::evaluate_json(request.as_bytes()).unwrap();
                assert_eq!(*answer, serde_json::to_value(&own).unwrap(), "{request}");
            }
        }
    }
    // Bad lines are reported on stderr by their input line number (blank lines count).
    for line in [4, 13, 21, 29, 38] {
        assert!(
            stderr.contains(&format!(": line {line}: ")),
            "line {line} reported:\n{stderr}"
        );
    }
    assert!(stderr.contains("35 answered, 5 errors"), "{stderr}");

    // Shards put end to end are the whole run, for any number of shards.
    for shards in [1usize, 2, 3, 4, 7, 40, 45] {
        let mut joined = String::new();
        for shard in 0..shards {
            let (code, out, stderr) = run_batch(
                &input,
                &[
                    "--shard",
                    &shard.to_string(),
                    "--shards",
                    &shards.to_string(),
                ],
            );
            assert_eq!(code, 0, "{stderr}");
            joined.push_str(&out);
        }
        assert_eq!(joined, whole, "{shards} shards");
    }

    // A shard that does not exist is a usage error, and writes nothing.
    let (code, out, stderr) = run_batch(&input, &["--shard", "4", "--shards", "4"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(out.is_empty());
}

#[test]
fn batch_plans_and_reads_standard_input() {
    let input = "{\"search\": {\"resolution\": 0.02}}\n{\"search\": {\"resolution\": -1}}\n";
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["batch", "--op", "plan", "--input", "-", "--output", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    let own = gaitplan::api::plan_json(input.lines().next().unwrap().as_bytes()).unwrap();
    assert_eq!(lines[0], serde_json::to_value(&own).unwrap());
    assert_eq!(lines[1]["error"]["code"], "invalid_field");
    // No progress bar when stderr is not a terminal.
    assert!(!String::from_utf8_lossy(&out.stderr).contains('\r'));
}
