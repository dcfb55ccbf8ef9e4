import os, sys; sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
import ngraw
p = ngraw.transient_plot(ngraw.read_rawfile(sys.argv[1]))
names = p['names']; col = names.index(sys.argv[2])
for t, v in zip(p['data'][0], p['data'][col]):
    print(f"{t:.6e} {v:.6f}")
