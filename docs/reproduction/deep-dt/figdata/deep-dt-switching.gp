# switching.sh /work/main/docs/reproduction/deep-dt --low 3e-5 --high 1e-4: gnuplot /work/main/docs/reproduction/deep-dt/figdata/deep-dt-switching.gp
set terminal pngcairo size 420,660 font 'sans,10'
set output '/work/main/docs/reproduction/deep-dt-switching.png'
set datafile separator tab
set multiplot layout 2,1 title 'stress against strain; dashed: the thresholds 3e-5 (fluid below) and 1e-4 (solid above)'
set logscale y; set format y '10^{%T}'; set xlabel 'strain'; set ylabel '{/Symbol s}_{xy}'
set yrange [2.57e-06:0.00136]
set arrow 1 from graph 0, first 3e-5 to graph 1, first 3e-5 nohead dt 2 lc rgb '#2ca02c'
set arrow 2 from graph 0, first 1e-4 to graph 1, first 1e-4 nohead dt 2 lc rgb '#d62728'
set title sprintf('{/Symbol f} = 0.7935, {/Symbol g}dot = 2e-6: 22 switches, solid %.0f%%', 100 * 0.635817909)
plot '/work/main/docs/reproduction/deep-dt/points/phi0.7935_rate2e-6_n2500_seed1_dt0.0475/series.tsv' skip 1 using 3:5 with lines lc rgb '#1f77b4' notitle
set title sprintf('{/Symbol f} = 0.795, {/Symbol g}dot = 2e-6: 6 switches, solid %.0f%%', 100 * 0.8949474737)
plot '/work/main/docs/reproduction/deep-dt/points/phi0.795_rate2e-6_n2500_seed1_dt0.0475/series.tsv' skip 1 using 3:5 with lines lc rgb '#1f77b4' notitle
unset multiplot
