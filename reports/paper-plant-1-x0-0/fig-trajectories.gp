# Redraw with: gnuplot fig-trajectories.gp (in this folder)
set encoding utf8
set terminal svg size 800,1380 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-trajectories.svg'
set multiplot layout 3,1
set title 'paper-plant-1-x0-0: X_t of trials 0, 1, 2 (Algorithm 1 (alg:control-algorithm))' noenhanced
set xlabel 't (log scale)' noenhanced
set ylabel 'X_t (components)' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
set logscale x
set format x '10^{%L}'
set mxtics 1
set xrange [0.499999995:1000]
set xtics add ('0' 0.499999995)
plot 'fig-trajectories.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'trial 0: X_t,1', \
     'fig-trajectories.dat' index 1 using 1:2 with lines dashtype 2 linecolor rgb '#0072b2' linewidth 2 title 'trial 0: X_t,2', \
     'fig-trajectories.dat' index 2 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'trial 1: X_t,1', \
     'fig-trajectories.dat' index 3 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 title 'trial 1: X_t,2', \
     'fig-trajectories.dat' index 4 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'trial 2: X_t,1', \
     'fig-trajectories.dat' index 5 using 1:2 with lines dashtype 2 linecolor rgb '#009e73' linewidth 2 title 'trial 2: X_t,2'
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
set title 'U_t of the same trials against ±u_max = ±1' noenhanced
set xlabel 't (log scale)' noenhanced
set ylabel 'U_t (components)' noenhanced
set logscale x
set format x '10^{%L}'
set mxtics 1
set xrange [0.499999995:1000]
set yrange [-1.15:1.15]
set xtics add ('0' 0.499999995)
plot 'fig-trajectories.dat' index 6 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'trial 0: U_t,1', \
     'fig-trajectories.dat' index 7 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'trial 1: U_t,1', \
     'fig-trajectories.dat' index 8 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'trial 2: U_t,1', \
     'fig-trajectories.dat' index 9 using 1:2 with lines dashtype 3 linecolor rgb '#000000' linewidth 2 title '±u_max', \
     'fig-trajectories.dat' index 10 using 1:2 with lines dashtype 3 linecolor rgb '#000000' linewidth 2 notitle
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
set title 'the fraction of blocks 0..τ in which the CE input was saturated (|ū_τ| = D = u_max - C = 0.6)' noenhanced
set xlabel 'τ (block t = κτ; log scale)' noenhanced
set ylabel 'fraction saturated' noenhanced
set logscale x
set format x '10^{%L}'
set mxtics 1
set xrange [0.499999995:499]
set yrange [0:1.05]
set xtics add ('0' 0.499999995)
plot 'fig-trajectories.dat' index 11 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'trial 0 (358 of 500 blocks)', \
     'fig-trajectories.dat' index 12 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'trial 1 (346 of 500 blocks)', \
     'fig-trajectories.dat' index 13 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'trial 2 (347 of 500 blocks)'
unset multiplot
