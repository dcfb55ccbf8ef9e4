"""Rewrite every PWL(...) r= td= in a deck as an explicit list up to TSTOP (one-line PWLs, with continuations joined)."""
import sys, re
sys.path.insert(0, __import__("os").path.dirname(__import__("os").path.abspath(__file__)))
from expand_pwl import expand, number
src, dst, tstop = sys.argv[1], sys.argv[2], float(sys.argv[3])
extra = sys.argv[4:]  # extra lines e.g. .options
lines = open(src).read().split('\n')
cards = []
for l in lines:
    if l.startswith('+') and cards:
        cards[-1] += ' ' + l[1:]
    else:
        cards.append(l)
out = []
for c in cards:
    m = re.match(r'^(\S+\s+\S+\s+\S+\s+)PWL\(([^)]*)\)\s*(.*)$', c, re.I)
    if m:
        head, body, rest = m.groups()
        f = [number(x) for x in body.replace(',', ' ').split()]
        pts = list(zip(f[0::2], f[1::2]))
        r = td = None
        for kv in rest.split():
            k, v = kv.split('=')
            if k.lower() == 'r': r = number(v)
            if k.lower() == 'td': td = number(v)
        p = expand(pts, r, td or 0.0, tstop)
        if p[0][0] > 0: p.insert(0, (0.0, p[0][1]))
        out.append(head + 'PWL(')
        for i in range(0, len(p), 4):
            out.append('+ ' + ' '.join(f'{t:.15g} {v:.15g}' for t, v in p[i:i+4]))
        out.append('+ )')
    elif c.lower().startswith('.end') and not c.lower().startswith('.ends'):
        out.extend(extra); out.append(c)
    else:
        out.append(c)
open(dst, 'w').write('\n'.join(out) + '\n')
