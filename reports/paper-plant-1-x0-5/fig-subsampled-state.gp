# Redraw with: gnuplot fig-subsampled-state.gp (in this folder)
set encoding utf8
set terminal svg size 800,920 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-subsampled-state.svg'
set multiplot layout 2,1
set title 'paper-plant-1-x0-5: bound on |X̄_τ| (theorem:stability-bound-all-epsilon) vs simulation' noenhanced
set xlabel 'τ (sub-sampled time; τ = 0 drawn at τ = 1)' noenhanced
set ylabel '|X̄_τ|' noenhanced
set key below noenhanced
set grid
set logscale x
set format x '10^{%L}'
set logscale y
set format y '10^{%L}'
plot 'fig-subsampled-state.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'median', \
     'fig-subsampled-state.dat' index 1 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 title '90th percentile', \
     'fig-subsampled-state.dat' index 2 using 1:2 with lines dashtype 4 linecolor rgb '#009e73' linewidth 2 title '0.95-quantile (1-δ)'
unset logscale
set format x '% h'
set format y '% h'
set autoscale
set title 'the simulated range τ ≤ 500 (linear axes)' noenhanced
set xlabel 'τ' noenhanced
set ylabel '|X̄_τ|' noenhanced
set xrange [0:500]
plot 'fig-subsampled-state.dat' index 3 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 notitle, \
     'fig-subsampled-state.dat' index 4 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 notitle, \
     'fig-subsampled-state.dat' index 5 using 1:2 with lines dashtype 4 linecolor rgb '#009e73' linewidth 2 notitle
unset multiplot
