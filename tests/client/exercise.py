"""Drives a running basplan server through the Python client that openapi-python-client
generated from its served OpenAPI document (tests/it/generated_client.rs runs this).

Usage: python3 exercise.py BASE_URL TOKEN EXAMPLES_DIR, with the generated package
`basplan_client` on PYTHONPATH. Every operation of the document is called through the
generated function, its answer parsed into the generated models, and checked against
what the request asked for. Prints `ok: ...` and exits 0, or raises.
"""

import json
import sys
from pathlib import Path

from basplan_client import AuthenticatedClient
from basplan_client.api.operations import healthz, metrics, readyz
from basplan_client.api.plans import (
    create_comparison,
    create_plan,
    get_joint_trajectory,
    get_plan,
    list_plans,
)
from basplan_client.api.robots import get_robot, list_robots
from basplan_client.api.streams import create_stream, stream_plan, stream_plan_ws
from basplan_client.models import (
    ComparisonRequest,
    EventEnd,
    EventSetpoints,
    Pace,
    Plan,
    PlanRequest,
    Problem,
    Report,
    StreamHeader,
)

base, token, examples = sys.argv[1], sys.argv[2], Path(sys.argv[3])
client = AuthenticatedClient(base_url=base, token=token, timeout=120.0)
case2 = json.loads((examples / "paper-case2-iiwa7.json").read_text())


def expect(cond, what):
    if not cond:
        raise AssertionError(what)


def events(text):
    """The events of an NDJSON stream body, parsed with the generated models by type."""
    models = {"header": StreamHeader, "setpoints": EventSetpoints, "end": EventEnd}
    out = []
    for line in text.splitlines():
        if line:
            data = json.loads(line)
            out.append(models[data["type"]].from_dict(data))
    return out


def check_stream(evs, samples_at_least):
    header, last = evs[0], evs[-1]
    expect(isinstance(header, StreamHeader), f"a stream starts with its header, not {header}")
    expect(isinstance(last, EventEnd), f"a stream ends with end, not {last}")
    seqs = [sp.seq for e in evs if isinstance(e, EventSetpoints) for sp in e.setpoints]
    seqs.append(last.setpoint.seq)
    expect(seqs == list(range(len(seqs))), "setpoints in sequence, none missing")
    expect(len(seqs) == header.setpoints, f"{len(seqs)} of {header.setpoints} setpoints")
    expect(len(seqs) >= samples_at_least, f"{len(seqs)} setpoints")
    expect(all(v == 0.0 for v in last.setpoint.velocities), "the stream ends at rest")
    return header


# Operations.
expect(healthz.sync_detailed(client=client).status_code == 200, "healthz")
expect(readyz.sync_detailed(client=client).status_code == 200, "readyz")
m = metrics.sync_detailed(client=client)
expect(m.status_code == 200 and b"basplan_" in m.content, "metrics with the token")

# Robots.
robots = list_robots.sync(client=client)
ids = [r.id for r in robots]
expect("kuka-iiwa7-r800" in ids and "ur5e" in ids, f"built-in robots listed: {ids}")
ur5e = get_robot.sync(client=client, id="ur5e")
expect(ur5e.id == "ur5e" and len(ur5e.joints) == 6, "the UR5e has six joints")
missing = get_robot.sync(client=client, id="no-such-robot")
expect(isinstance(missing, Problem) and missing.status == 404, f"an unknown robot: {missing}")

# Plans: the paper's case 2, built from the shipped file with the generated models.
plan = create_plan.sync(client=client, body=PlanRequest.from_dict(case2))
expect(isinstance(plan, Plan), f"a plan, got {plan}")
expect(len(plan.samples) == 151, f"151 samples, got {len(plan.samples)}")
expect(plan.summary.flagged_samples == 0, "no flagged sample")
expect(plan.summary.samples_within_band == 151, "every sample within the band")
expect(plan.summary.max_error <= plan.summary.error_band, "the band holds")
again = get_plan.sync(client=client, id=plan.id)
expect(again.samples[-1].joints == plan.samples[-1].joints, "the stored plan is the plan")
listed = list_plans.sync(client=client)
expect(any(p.id == plan.id for p in listed), "the list holds it")
ros = get_joint_trajectory.sync(client=client, id=plan.id)
expect(ros.joint_names == plan.joint_names and len(ros.points) > 0, "a JointTrajectory")

# A bad request answers a problem the client parses, every error listed.
bad = dict(case2, duration=-1.0, sample_interval=0.0)
problem = create_plan.sync(client=client, body=PlanRequest.from_dict(bad))
expect(isinstance(problem, Problem) and problem.status == 422, f"a 422, got {problem}")
pointers = sorted(e.pointer for e in problem.errors)
expect(pointers == ["/duration", "/sample_interval"], f"both fields named: {pointers}")

# Streams: the stored plan, and plan-as-you-stream; NDJSON, as fast as read.
ndjson = {"Accept": "application/x-ndjson"}
with_ndjson = AuthenticatedClient(base_url=base, token=token, timeout=120.0, headers=ndjson)
r = stream_plan.sync_detailed(client=with_ndjson, id=plan.id, pace=Pace.ASAP, batch=10)
expect(r.status_code == 200, f"stream status {r.status_code}")
header = check_stream(events(r.content.decode()), 151)
expect(header.plan_id == plan.id, "the header names the plan")
r = create_stream.sync_detailed(client=with_ndjson, body=PlanRequest.from_dict(case2), pace=Pace.ASAP)
expect(r.status_code == 201, f"plan-as-you-stream status {r.status_code}")
live = check_stream(events(r.content.decode()), 151)
stored = get_plan.sync(client=client, id=live.plan_id)
expect(isinstance(stored, Plan) and len(stored.samples) == 151, f"the streamed plan is stored: {stored}")
# The WebSocket route needs an upgrade, which a plain HTTP client does not send.
ws = stream_plan_ws.sync(client=client, id=plan.id)
expect(isinstance(ws, Problem) and ws.status == 400, f"the WebSocket route without upgrade: {ws}")

# Comparisons: a small run of the paper's experiments.
request = ComparisonRequest.from_dict(
    {
        "request": case2,
        "options": {"runs": 2, "algorithms": ["bas", "dls"], "sweeps": [], "bands": [0.001]},
    }
)
report = create_comparison.sync(client=client, body=request)
expect(isinstance(report, Report), f"a report, got {report}")
algorithms = sorted({run.algorithm.value for run in report.runs})
expect(algorithms == ["bas", "dls"], f"both algorithms ran: {algorithms}")

print(f"ok: plan {plan.id}, {len(listed)} listed, streams of {header.setpoints} and "
      f"{live.setpoints} setpoints, {len(report.runs)} comparison runs")
