# Redraw with: gnuplot fig-control-norm.gp (in this folder)
set encoding utf8
set terminal svg size 800,500 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-control-norm.svg'
set title 'paper-plant-1-x0-20: |U_t| at block starts over 100 trials, against u_max = 1' noenhanced
set xlabel 't (log scale; block starts only: t mod κ = 0, κ = 2)' noenhanced
set ylabel '|U_t|' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
set logscale x
set format x '10^{%L}'
set mxtics 1
set xrange [0.499999995:994]
set xtics add ('0' 0.499999995)
plot 'fig-control-norm.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'largest over the trials', \
     'fig-control-norm.dat' index 1 using 1:2 with lines dashtype 2 linecolor rgb '#0072b2' linewidth 2 title '90th percentile', \
     'fig-control-norm.dat' index 2 using 1:2 with lines dashtype 3 linecolor rgb '#000000' linewidth 2 title 'u_max'
