# The coexistence hunt over phi = 0.7935 0.795 (N=2500): gnuplot docs/reproduction/deep-hunt/hunt.gp
set terminal pngcairo size 1400,560 font 'sans,10'
set output 'docs/reproduction/deep-hunt/hunt.png'
set datafile separator tab
set multiplot layout 1,2 title 'rheod, N = 2500: the coexistence hunt'
set title 'bimodality against rate (filled: bimodal by get-hist)'
set logscale x; set format x '10^{%T}'
set xlabel 'shear rate {/Symbol g}dot'; set ylabel 'bimodality coefficient BC'
set arrow 1 from graph 0, first 5./9 to graph 1, first 5./9 nohead dt 2 lc rgb '#888888'
set key top left
plot '< tail -n +2 docs/reproduction/deep-hunt/phi0.7935/scan.tsv | sort -g' using 1:9 with linespoints lc 1 pt 6 title '{/Symbol f} = 0.7935', \
     '< tail -n +2 docs/reproduction/deep-hunt/phi0.7935/scan.tsv | sort -g' using 1:($10 == 1 ? $9 : 1/0) with points lc 1 pt 7 ps 1.5 notitle, \
     '< tail -n +2 docs/reproduction/deep-hunt/phi0.795/scan.tsv | sort -g' using 1:9 with linespoints lc 2 pt 6 title '{/Symbol f} = 0.795', \
     '< tail -n +2 docs/reproduction/deep-hunt/phi0.795/scan.tsv | sort -g' using 1:($10 == 1 ? $9 : 1/0) with points lc 2 pt 7 ps 1.5 notitle
set title 'share of the window spent solid (the switching detector)'
set ylabel 'solid share'; set yrange [0:1]
set arrow 1 from graph 0, first 0.5 to graph 1, first 0.5 nohead dt 2 lc rgb '#888888'
plot '< tail -n +2 docs/reproduction/deep-hunt/phi0.7935/switches.tsv | sort -g' using 1:12 with linespoints lc 1 pt 7 title '{/Symbol f} = 0.7935', \
     '< tail -n +2 docs/reproduction/deep-hunt/phi0.795/switches.tsv | sort -g' using 1:12 with linespoints lc 2 pt 7 title '{/Symbol f} = 0.795'
unset multiplot
