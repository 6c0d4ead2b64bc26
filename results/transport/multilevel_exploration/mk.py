import numpy as np
d=np.load("/tmp/h13/lu.npz"); xu,Y=d["x"],d["y"]
for s in (4,10):
    xs, ys = xu[::s], Y[: len(Y) // s]
    np.savez(f"/tmp/h13/lu{s}.npz", x=xs, a=np.full(len(xs),1/len(xs)), y=ys, b=np.full(len(ys),1/len(ys)))
    print(s, xs.shape, ys.shape)
print(xu.min(0), xu.max(0), Y.min(0), Y.max(0), len(np.unique(xu,axis=0)))
