# Redraw with: gnuplot fig-subsampled-state.gp (in this folder)
set encoding utf8
set terminal svg size 800,920 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-subsampled-state.svg'
set multiplot layout 2,1
set title 'paper-plant-1-x0-0: bound on |X̄_τ| (Theorem 2 (theorem:stability-bound-all-epsilon)) vs simulation' noenhanced
set xlabel 'τ (sub-sampled time t = κτ; log scale)' noenhanced
set ylabel '|X̄_τ| (axis: log log(1 + |X̄_τ|))' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
set logscale x
set format x '10^{%L}'
set mxtics 1
set nonlinear y via log10(log10(1+y)) inverse 10**(10**y)-1
set yrange [0.1:5]
set ytics ('0.1' 0.1, '0.2' 0.2, '0.5' 0.5, '1' 1, '2' 2, '5' 5)
set mytics 1
set xrange [0.499999995:500]
set xtics add ('0' 0.499999995)
plot 'fig-subsampled-state.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'median', \
     'fig-subsampled-state.dat' index 1 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 title '90th percentile', \
     'fig-subsampled-state.dat' index 2 using 1:2 with lines dashtype 4 linecolor rgb '#009e73' linewidth 2 title '0.95-quantile (1-δ)'
unset logscale
unset nonlinear y
unset object
unset label
set format x '% h'
set format y '% h'
set autoscale
set xtics autofreq
set ytics autofreq
set mxtics default
set mytics default
set title 'the simulated range τ ≤ 500 (linear |X̄_τ|)' noenhanced
set xlabel 'τ (log scale)' noenhanced
set ylabel '|X̄_τ|' noenhanced
set logscale x
set format x '10^{%L}'
set mxtics 1
set xrange [0.499999995:500]
set xtics add ('0' 0.499999995)
plot 'fig-subsampled-state.dat' index 3 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 notitle, \
     'fig-subsampled-state.dat' index 4 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 notitle, \
     'fig-subsampled-state.dat' index 5 using 1:2 with lines dashtype 4 linecolor rgb '#009e73' linewidth 2 notitle
unset multiplot
