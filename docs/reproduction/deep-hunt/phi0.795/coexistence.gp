# Stress distributions near coexistence (phi=0.795, N=2500): gnuplot docs/reproduction/deep-hunt/phi0.795/coexistence.gp
set terminal pngcairo size 1500,480 font 'sans,10'
set output 'docs/reproduction/deep-hunt/phi0.795/coexistence.png'
set datafile separator tab
set multiplot layout 1,3 title 'rheod, {/Symbol f} = 0.795, N = 2500: most even between the states at {/Symbol g}dot = 6.813e-07'
set xlabel 'shear stress {/Symbol s}'
set logscale x; set format x '10^{%T}'; set ylabel 'P(ln {/Symbol s})'
plot 'docs/reproduction/deep-hunt/phi0.795/hist-6.813e-07.tsv' skip 1 using 1:6 with histeps lw 2 lc rgb '#d62728' title '{/Symbol g}dot = 6.813e-07', \
     'docs/reproduction/deep-hunt/phi0.795/hist-1e-6.tsv' skip 1 using 1:6 with histeps lc rgb '#aaaaaa' title '1e-6'
unset logscale; set format x '%g'
set xlabel 'strain {/Symbol g}'; set ylabel 'shear stress {/Symbol s}'
set logscale y; set format y '10^{%T}'
plot 'docs/reproduction/deep-hunt/phi0.795/series-6.813e-07.tsv' skip 1 using 3:5 with lines lc rgb '#1f77b4' notitle
unset logscale; set format y '%g'; set logscale x; set format x '10^{%T}'
set xlabel 'shear rate {/Symbol g}dot'; set ylabel 'bimodality coefficient BC'
set arrow from graph 0, first 5./9 to graph 1, first 5./9 nohead dt 2 lc rgb '#888888'
plot '< tail -n +2 docs/reproduction/deep-hunt/phi0.795/scan.tsv | sort -g' using 1:9 with linespoints pt 7 lc rgb '#2ca02c' title 'BC (5/9 dashed)'
unset multiplot
