# Redraw with: gnuplot fig-operating-characteristic.gp (in this folder)
set encoding utf8
set terminal svg size 800,1840 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-operating-characteristic.svg'
set multiplot layout 4,1
set title 'example: prop:estim-bound (budget 200, batches of 32, α_stop = 0.005)' noenhanced
set xlabel 'true violation rate p (δ = 0.05)' noenhanced
set ylabel 'probability; trials / budget' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
set xrange [0:0.15]
plot 'fig-operating-characteristic.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'P(PASS)', \
     'fig-operating-characteristic.dat' index 1 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'P(FAIL)', \
     'fig-operating-characteristic.dat' index 2 using 1:2 with lines dashtype 2 linecolor rgb '#999999' linewidth 2 title 'P(INCONCLUSIVE): the budget reached', \
     'fig-operating-characteristic.dat' index 3 using 1:2 with lines dashtype 4 linecolor rgb '#0072b2' linewidth 2 title 'E[trials] / budget', \
     'fig-operating-characteristic.dat' index 4 using 1:2 with lines dashtype 3 linecolor rgb '#000000' linewidth 2 title 'p = δ (the claim''s boundary)'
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
set title 'prop:estim-bound-all-time (budget 1000, batches of 32, α_stop = 0.005)' noenhanced
set xlabel 'true violation rate p (δ = 0.05)' noenhanced
set ylabel 'probability; trials / budget' noenhanced
set xrange [0:0.15]
plot 'fig-operating-characteristic.dat' index 5 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 6 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 7 using 1:2 with lines dashtype 2 linecolor rgb '#999999' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 8 using 1:2 with lines dashtype 4 linecolor rgb '#0072b2' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 9 using 1:2 with lines dashtype 3 linecolor rgb '#000000' linewidth 2 notitle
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
set title 'prop:stability-random-varying-param (+2) (budget 1000, batches of 32, α_stop = 0.005, G = 16)' noenhanced
set xlabel 'true violation rate p (δ = 0.05)' noenhanced
set ylabel 'probability; trials / budget' noenhanced
set xrange [0:0.15]
plot 'fig-operating-characteristic.dat' index 10 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 11 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 12 using 1:2 with lines dashtype 2 linecolor rgb '#999999' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 13 using 1:2 with lines dashtype 4 linecolor rgb '#0072b2' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 14 using 1:2 with lines dashtype 3 linecolor rgb '#000000' linewidth 2 notitle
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
set title 'eqn:combined-main-result-2 (budget 1000, batches of 32, α_stop = 0.005, G = 16)' noenhanced
set xlabel 'true violation rate p (δ = 0.025)' noenhanced
set ylabel 'probability; trials / budget' noenhanced
set xrange [0:0.075]
plot 'fig-operating-characteristic.dat' index 15 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 16 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 17 using 1:2 with lines dashtype 2 linecolor rgb '#999999' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 18 using 1:2 with lines dashtype 4 linecolor rgb '#0072b2' linewidth 2 notitle, \
     'fig-operating-characteristic.dat' index 19 using 1:2 with lines dashtype 3 linecolor rgb '#000000' linewidth 2 notitle
unset multiplot
