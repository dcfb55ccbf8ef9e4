import os, sys; sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
import ngraw
for path in sys.argv[1:]:
    for p in ngraw.read_rawfile(path):
        t = p['data'][0]
        print(path, '|', p['title'], '|', p['plotname'], '| n =', len(t))
        print('  vars:', p['names'])
        print('  first times:', t[:6])
        print('  last times:', t[-4:])
