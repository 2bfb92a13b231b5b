# Redraw with: gnuplot fig-state-norm.gp (in this folder)
set encoding utf8
set terminal svg size 800,500 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-state-norm.svg'
set title 'paper-plant-2: |X_t| at block starts t = κτ over 100 trials (Algorithm 1)' noenhanced
set xlabel 't (log scale; block starts only: t mod κ = 0, κ = 2)' noenhanced
set ylabel '|X_t|' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
set logscale x
set format x '10^{%L}'
set mxtics 1
set xrange [0.499999995:1000]
set xtics add ('0' 0.499999995)
plot 'fig-state-norm.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'median', \
     'fig-state-norm.dat' index 1 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 title '90th percentile'
