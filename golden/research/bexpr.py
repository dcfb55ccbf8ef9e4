"""bexpr.py [--param | --card] ARG... : run each ARG through ngspice 39 and print v(n) or the error.

Default: ARG is an expression, run as `B1 n 0 V=ARG` into a 1-ohm load at `.op`.
--param: ARG is a `.param` expression, run as `.param p = {ARG}` and `V1 n 0 DC {p}`.
--card:  ARG is a whole card (E/F/G/H/B forms) driving node n (1-ohm load), with
         `V1 a 0 DC 3` and `R1 a 0 1` in the deck."""
import os, re, subprocess, sys, tempfile

def deck(arg, mode):
    if mode == '--param':
        body = f".param p = {{{arg}}}\nV1 n 0 DC {{p}}\nR1 n 0 1\n"
    elif mode == '--card':
        body = f"V1 a 0 DC 3\nR1 a 0 1\n{arg}\nR6 n 0 1\n"
    else:
        body = f"B1 n 0 V={arg}\nR1 n 0 1\n"
    return f"bexpr\n{body}.control\nop\nprint v(n)\n.endc\n.end\n"

def run(arg, mode):
    with tempfile.NamedTemporaryFile('w', suffix='.cir', delete=False) as f:
        f.write(deck(arg, mode))
        name = f.name
    try:
        out = subprocess.run(['ngspice', '-n', '-b', name], capture_output=True, text=True,
                             timeout=30)
        text = out.stdout + out.stderr
    except subprocess.TimeoutExpired:
        text = 'TIMEOUT'
    finally:
        os.unlink(name)
    m = re.search(r'v\(n\) = (\S+)', text)
    if m:
        return m.group(1)
    errs = [l.strip() for l in text.splitlines()
            if re.search(r'rror|out of range|aborted|failed|Undefined|no such|not enough', l)]
    return 'ERROR: ' + ' | '.join(errs[:4])

mode = next((a for a in sys.argv[1:] if a in ('--param', '--card')), None)
for arg in [a for a in sys.argv[1:] if a not in ('--param', '--card')]:
    print(f'{arg:44s} -> {run(arg, mode)}')
