* RC section subcircuits, included by netlists/param_subckt_include.cir.
* rcsec: a - r/2 - m - r/2 - b, with c from b to ground (internal node m).
.subckt rcsec a b r=1k c=1n
R1 a m {r/2}
R2 m b {r/2}
C1 b 0 {c}
.ends rcsec
* twosec: a 0 V ammeter (vsense) then two rcsec sections, the second with twice the
* resistance and half the capacitance of the first.
.subckt twosec in out rs=1k cs=1n
Vsense in x 0
X1 x mid rcsec r={rs} c={cs}
X2 mid out rcsec r='rs*2' c={cs/2}
.ends twosec
