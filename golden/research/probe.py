"""probe.py RAW VEC T... : print a vector's (interpolated) value at given times."""
import os, sys; sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
import ngraw
p = ngraw.transient_plot(ngraw.read_rawfile(sys.argv[1]))
col = p['names'].index(sys.argv[2])
for t in sys.argv[3:]:
    print(sys.argv[2], t, ngraw.interpolate(p['data'][0], p['data'][col], float(t)))
ys = p['data'][col]
print('min', min(ys), 'max', max(ys), 'points', len(ys))
