"""deploy/k8s: every kustomization renders (kubectl's built-in kustomize),
validates against the Kubernetes JSON schemas (kubernetes-validate, strict,
at the oldest and newest version the README names), and holds what README
"Kubernetes" says: its resource table and its settings table are read and
compared with the rendered objects."""
import os
import pathlib
import re
import subprocess
import sys
import tempfile

import kubernetes_validate
import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[2]
K8S = ROOT / "deploy" / "k8s"
BIN = ROOT / "target" / "release" / "prot2prot"
KUBECTL = pathlib.Path(sys.executable).parent / "kubectl"


def readme_section() -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index("\n## Kubernetes\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else len(text)]


def readme_table(first_header: str) -> dict[str, str]:
    """The rows of the README table whose first column is `first_header`."""
    rows, inside = {}, False
    for line in readme_section().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_header:
            inside = True
        elif inside and line.startswith("|"):
            if not set(cells[0]) <= set("-: "):
                rows[cells[0]] = cells[1]
        elif inside:
            break
    assert rows, f"README Kubernetes: no table starting with | {first_header} |"
    return rows


def schema_versions() -> list[str]:
    m = re.search(r"schemas\s+of\s+Kubernetes\s+(\d+\.\d+)\s+and\s+(\d+\.\d+)", readme_section())
    assert m, "README Kubernetes names no schema versions"
    return [f"{v}.0" for v in m.groups()]


def render(path: pathlib.Path) -> list[dict]:
    out = subprocess.run(
        [str(KUBECTL), "kustomize", str(path)], capture_output=True, text=True
    )
    assert out.returncode == 0, f"kustomize {path}: {out.stderr}"
    return [d for d in yaml.safe_load_all(out.stdout) if d]


def queue_depth_variant(tmp: pathlib.Path) -> pathlib.Path:
    """The base with the queue-depth HPA component, as an overlay would use it."""
    (tmp / "kustomization.yaml").write_text(
        yaml.safe_dump(
            {
                "apiVersion": "kustomize.config.k8s.io/v1beta1",
                "kind": "Kustomization",
                # kustomize takes relative paths only.
                "resources": [os.path.relpath(K8S / "base", tmp)],
                "components": [os.path.relpath(K8S / "components" / "hpa-queue-depth", tmp)],
            }
        )
    )
    return tmp


KUSTOMIZATIONS = ["base", "overlays/example", "batch"]


@pytest.fixture(scope="module")
def rendered() -> dict[str, list[dict]]:
    out = {k: render(K8S / k) for k in KUSTOMIZATIONS}
    with tempfile.TemporaryDirectory() as tmp:
        out["queue-depth"] = render(queue_depth_variant(pathlib.Path(tmp)))
    return out


def one(docs: list[dict], kind: str, name: str | None = None) -> dict:
    found = [
        d
        for d in docs
        if d["kind"] == kind and (name is None or d["metadata"]["name"] == name)
    ]
    assert len(found) == 1, f"{kind} {name}: {len(found)} found"
    return found[0]


def container(docs: list[dict], kind: str) -> dict:
    return one(docs, kind)["spec"]["template"]["spec"]["containers"][0]


@pytest.mark.parametrize("name", KUSTOMIZATIONS + ["queue-depth"])
def test_every_object_validates_against_the_schemas(rendered, name):
    for version in schema_versions():
        for doc in rendered[name]:
            kubernetes_validate.validate(doc, version, strict=True)


def test_the_resources_are_those_the_readme_lists(rendered):
    table = readme_table("kustomization")
    assert set(table) == {f"`deploy/k8s/{k}`" for k in KUSTOMIZATIONS}, table
    for k in KUSTOMIZATIONS:
        listed = set(re.findall(r"([A-Z][A-Za-z]+) `([^`]+)`", table[f"`deploy/k8s/{k}`"]))
        # Generated ConfigMaps carry a content hash: name-<hash>.
        have = {
            (d["kind"], re.sub(r"-[a-z0-9]{10}$", "", d["metadata"]["name"])
             if d["kind"] == "ConfigMap" else d["metadata"]["name"])
            for d in rendered[k]
        }
        assert have == listed, f"{k}: rendered {sorted(have)}, README {sorted(listed)}"


def test_the_deployment_is_as_the_readme_says(rendered):
    s = readme_table("setting")
    docs = rendered["base"]
    pod = one(docs, "Deployment")["spec"]["template"]["spec"]
    c = container(docs, "Deployment")
    probes = s["probes"]
    assert c["readinessProbe"]["httpGet"]["path"] == "/readyz" and "readiness `/readyz`" in probes
    assert c["livenessProbe"]["httpGet"]["path"] == "/healthz" and "liveness `/healthz`" in probes
    startup = c["startupProbe"]
    assert startup["httpGet"]["path"] == "/readyz"
    m = re.search(r"startup `/readyz` \(every (\d+) s, up to (\d+) times: (\d+) min\)", probes)
    assert m, probes
    period, times, minutes = map(int, m.groups())
    assert (startup["periodSeconds"], startup["failureThreshold"]) == (period, times)
    assert period * times == minutes * 60
    # The start-up budget covers the start measured for the README.
    measured = re.search(r"ready\s+(\d+)\s+s\s+after\s+start", readme_section())
    assert measured and int(measured.group(1)) * 4 <= period * times, "start-up budget too tight"

    m = re.fullmatch(r"(\S+) CPU / (\S+) CPU, (\d+) MiB / (\d+) MiB", s["requests / limits"])
    assert m, s["requests / limits"]
    res = c["resources"]
    assert (res["requests"]["cpu"], res["limits"]["cpu"]) == m.groups()[:2]
    assert (res["requests"]["memory"], res["limits"]["memory"]) == (
        f"{m.group(3)}Mi",
        f"{m.group(4)}Mi",
    )

    sec = s["security"]
    psc, csc = pod["securityContext"], c["securityContext"]
    uid = int(re.search(r"non-root \(uid (\d+)\)", sec).group(1))
    assert psc["runAsNonRoot"] and psc["runAsUser"] == uid
    assert "read-only root filesystem" in sec and csc["readOnlyRootFilesystem"]
    assert csc["capabilities"]["drop"] == ["ALL"] and not csc["allowPrivilegeEscalation"]
    writable = re.findall(r"`(/[^`]+)`", sec.split("writable:")[1])
    assert sorted(v["mountPath"] for v in c["volumeMounts"]) == sorted(writable)

    m = re.search(r"(\d+) s preStop pause; grace (\d+) s > the (\d+) s deadline", s["termination"])
    assert m, s["termination"]
    pause, grace, deadline = map(int, m.groups())
    assert c["lifecycle"]["preStop"]["exec"]["command"] == ["sleep", str(pause)]
    assert pod["terminationGracePeriodSeconds"] == grace > pause + deadline
    config = one(docs, "ConfigMap")["data"]
    assert int(config["PROT2PROT_DEADLINE_MS"]) == deadline * 1000

    hpa = one(docs, "HorizontalPodAutoscaler")["spec"]
    m = re.fullmatch(r"(\d+)–(\d+) replicas, (\d+) % CPU", s["HPA"])
    assert m, s["HPA"]
    assert (hpa["minReplicas"], hpa["maxReplicas"]) == (int(m.group(1)), int(m.group(2)))
    assert hpa["metrics"][0]["resource"]["target"]["averageUtilization"] == int(m.group(3))
    assert "replicas" not in one(docs, "Deployment")["spec"], "the HPA owns the replica count"
    pdb = one(docs, "PodDisruptionBudget")["spec"]
    assert s["PDB"] == f"minAvailable {pdb['minAvailable']}"
    assert pdb["minAvailable"] < hpa["minReplicas"]
    labels = one(docs, "Deployment")["spec"]["selector"]["matchLabels"]
    assert pdb["selector"]["matchLabels"] == labels == one(docs, "Service")["spec"]["selector"]


def test_the_structure_cache_is_per_pod_in_the_base_and_shared_in_the_example(rendered):
    def cache(docs):
        vols = one(docs, "Deployment")["spec"]["template"]["spec"]["volumes"]
        return next(v for v in vols if v["name"] == "structures")

    assert "emptyDir" in cache(rendered["base"])
    shared = cache(rendered["overlays/example"])
    assert set(shared) == {"name", "persistentVolumeClaim"}
    pvc = one(rendered["overlays/example"], "PersistentVolumeClaim")
    assert shared["persistentVolumeClaim"]["claimName"] == pvc["metadata"]["name"]
    assert pvc["spec"]["accessModes"] == ["ReadWriteMany"]
    assert all(d["metadata"].get("namespace", "prot2prot") == "prot2prot"
               for d in rendered["overlays/example"])


def test_the_queue_depth_variant_scales_on_a_metric_the_service_exports(rendered):
    metric = one(rendered["queue-depth"], "HorizontalPodAutoscaler")["spec"]["metrics"]
    assert [m["type"] for m in metric] == ["Pods"]
    name = metric[0]["pods"]["metric"]["name"]
    source = (ROOT / "src/server/metrics.rs").read_text()
    assert 'Some("prot2prot".into())' in source and '"render_queue_depth"' in source
    assert name == "prot2prot_render_queue_depth"
    rule = yaml.safe_load((K8S / "components/hpa-queue-depth/prometheus-adapter-rule.yaml").read_text())
    assert rule["rules"][0]["name"]["as"] == name and name in rule["rules"][0]["seriesQuery"]


def env_names(*args: str) -> set[str]:
    out = subprocess.run([str(BIN), *args, "--help"], capture_output=True, text=True, check=True)
    return set(re.findall(r"env: (\w+)=", out.stdout))


def test_config_maps_set_only_real_settings(rendered):
    serve = env_names("serve")
    assert "PROT2PROT_QUEUE" in serve
    config = one(rendered["base"], "ConfigMap")["data"]
    assert set(config) <= serve, set(config) - serve
    batch_env = {
        k
        for d in rendered["batch"]
        if d["kind"] == "ConfigMap" and d["metadata"]["name"].startswith("prot2prot-batch-config")
        for k in d["data"]
    }
    # batch fetches with the service's settings (README: Batch rendering).
    assert batch_env and batch_env <= serve | env_names("batch"), batch_env


def test_the_batch_job_shards_by_index(rendered, tmp_path):
    docs = rendered["batch"]
    job = one(docs, "Job")["spec"]
    assert job["completionMode"] == "Indexed"
    c = container(docs, "Job")
    env = {e["name"]: e["value"] for e in c.get("env", [])}
    assert int(env["PROT2PROT_SHARD_COUNT"]) == job["completions"] >= job["parallelism"]
    assert c["args"][0] == "batch"
    # The manifest path is the jobs ConfigMap's key where it is mounted.
    mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    vols = {v["name"]: v for v in job["template"]["spec"]["volumes"]}
    jobs_cm = next(d for d in docs if d["kind"] == "ConfigMap" and "jobs.jsonl" in d.get("data", {}))
    vol = next(n for n, v in vols.items() if v.get("configMap", {}).get("name") == jobs_cm["metadata"]["name"])
    assert c["args"][1] == f"{mounts[vol]}/jobs.jsonl"
    assert c["args"][c["args"].index("--out") + 1] == mounts["out"]
    assert c["securityContext"]["readOnlyRootFilesystem"]
    # Exit codes that no retry changes fail the index at once.
    rule = job["podFailurePolicy"]["rules"][0]
    assert rule["action"] == "FailIndex" and set(rule["onExitCodes"]["values"]) == {2, 3, 4}
    # The example list is usable, and every shard gets jobs.
    manifest = tmp_path / "jobs.jsonl"
    manifest.write_text(jobs_cm["data"]["jobs.jsonl"])
    count = job["completions"]
    env = {k: v for k, v in os.environ.items() if k not in ("JOB_COMPLETION_INDEX",)}
    for i in range(count):
        out = subprocess.run(
            [str(BIN), "batch", str(manifest), "--out", str(tmp_path / "out"), "--check",
             "--shard-index", str(i), "--shard-count", str(count)],
            capture_output=True, text=True, env=env,
        )
        assert out.returncode == 0, out.stderr
        assert re.search(rf"shard {i}/{count}: [1-9]\d* jobs: ", out.stderr), out.stderr
