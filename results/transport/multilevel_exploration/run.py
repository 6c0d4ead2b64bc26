import sys, json, time, numpy as np
from otbench.transport import TransportProblem, solve
d=np.load(sys.argv[1]); p=TransportProblem(d["x"],d["a"],d["y"],d["b"])
params=json.loads(sys.argv[3]) if len(sys.argv)>3 else {}
solve(TransportProblem.from_arrays([[0.0, 0.0], [1.0, 0.0]], None, [[0.0, 1.0]], None), sys.argv[2])
t=time.perf_counter()
r=solve(p, sys.argv[2], keep_plan=False, **params)
import resource
print(sys.argv[2], params, r.status, r.value, r.relative_gap, round(time.perf_counter()-t,2), "s", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss//1024, "MB", {k:r.info.get(k) for k in r.info if k!='round_seconds'}, r.info.get('round_seconds'))
