# Flow curve under stress control against rate control (phi=0.795, N=2500): gnuplot docs/reproduction/deep-stress/run2/stress-ramp.gp
set terminal pngcairo size 900,650 font 'sans,10'
set output 'docs/reproduction/deep-stress/run2/stress-ramp.png'
set datafile separator tab
set title 'rheod, {/Symbol f} = 0.795, N = 2500: rate control and stress control (steps)'
set logscale xy
set format x '10^{%T}'
set format y '10^{%T}'
set key top left
set xlabel 'shear rate {/Symbol g}dot (at the left edge: held at rest, the rate 0)'
set ylabel 'shear stress {/Symbol s}'
set xrange [1.67e-07 / 2:*]
set arrow from 1.67e-07 * 1.6, graph 0 to 1.67e-07 * 1.6, graph 1 nohead dt 3 lc rgb '#888888'
plot 'docs/reproduction/deep-stress/rate-curve-0.795.tsv' skip 1 using 1:2:3 with yerrorbars pt 7 ps 1.3 lc rgb '#1f77b4' title 'rate control', \
     'docs/reproduction/deep-stress/run2/curve-up.tsv' skip 1 using ($3 <= 1e-9 ? 1.67e-07 : 1/0):2 with points pt 8 ps 1.8 lc rgb '#d62728' title 'stress control, up: at rest', \
     'docs/reproduction/deep-stress/run2/curve-down.tsv' skip 1 using ($3 <= 1e-9 ? 1.67e-07 * 1.25 : 1/0):2 with points pt 10 ps 1.8 lc rgb '#2ca02c' title 'stress control, down: at rest', \
     'docs/reproduction/deep-stress/run2/curve-up.tsv' skip 1 using 3:2:4 with xerrorbars pt 9 lc rgb '#d62728' title 'stress control, up', \
     '' skip 1 using 3:2 with lines lc rgb '#d62728' notitle, \
     'docs/reproduction/deep-stress/run2/curve-down.tsv' skip 1 using 3:2:4 with xerrorbars pt 11 lc rgb '#2ca02c' title 'stress control, down', \
     '' skip 1 using 3:2 with lines lc rgb '#2ca02c' notitle
