# Redraw with: gnuplot fig-ledger-waterfall.gp (in this folder)
set encoding utf8
set terminal svg size 800,920 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-ledger-waterfall.svg'
set multiplot layout 2,1
set title 'example-certified: where the orders of τ_0'' go (calibrated chain, cumulative in proof order; S solid, C hatched, X outlined)' noenhanced
set xlabel 'step (see the key)' noenhanced
set ylabel 'log10 τ_0'' (blocks)' noenhanced
set key below noenhanced maxcols 1 width 1 height 1
set grid
set xrange [-0.6:10.6]
plot 'fig-ledger-waterfall.dat' index 0 using 1:2 with filledcurves closed fillstyle solid 0.25 border dashtype 1 linecolor rgb '#999999' linewidth 2 title '0 the paper: log10 τ_0'' 21.59, log10 B 21.81', \
     'fig-ledger-waterfall.dat' index 1 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '1 bmsb (S): τ_0'' -3.87, B -3.87', \
     'fig-ledger-waterfall.dat' index 2 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '2 gram-upper (S): τ_0'' -0.21, B -0.21', \
     'fig-ledger-waterfall.dat' index 3 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title '3 estim-envelope (X): τ_0'' -8.16, B -8.16', \
     'fig-ledger-waterfall.dat' index 4 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '4 ce-error (S): τ_0'' -3.37, B -3.37', \
     'fig-ledger-waterfall.dat' index 5 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '5 noise-joint (S): τ_0'' -0.25, B -0.26', \
     'fig-ledger-waterfall.dat' index 6 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '6 nominal-drift (S): τ_0'' -0.42, B -0.38', \
     'fig-ledger-waterfall.dat' index 7 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '7 eps-uniform (S): τ_0'' +0.00, B +0.00', \
     'fig-ledger-waterfall.dat' index 8 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '8 growth (S): τ_0'' +0.00, B -0.72', \
     'fig-ledger-waterfall.dat' index 9 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title '9 fold-K (S): τ_0'' +0.00, B -3.96', \
     'fig-ledger-waterfall.dat' index 10 using 1:2 with filledcurves closed fillstyle solid 0.25 border dashtype 1 linecolor rgb '#000000' linewidth 2 title '10 end of the calibrated chain: 5.31, total -16.28', \
     'fig-ledger-waterfall.dat' index 11 using 1:2 with points dashtype 1 linecolor rgb '#000000' linewidth 2 title 'T_0(δ/2)/κ after each step (τ_0'' ≥ it)'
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
set title 'log10 B(τ*) at τ* = 5000 blocks' noenhanced
set xlabel 'step' noenhanced
set ylabel 'log10 B(τ*)' noenhanced
set xrange [-0.6:10.6]
plot 'fig-ledger-waterfall.dat' index 12 using 1:2 with filledcurves closed fillstyle solid 0.25 border dashtype 1 linecolor rgb '#999999' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 13 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 14 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 15 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 16 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 17 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 18 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 19 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 20 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 21 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-ledger-waterfall.dat' index 22 using 1:2 with filledcurves closed fillstyle solid 0.25 border dashtype 1 linecolor rgb '#000000' linewidth 2 title '10 end of the calibrated chain: 0.89, total -20.92', \
     'fig-ledger-waterfall.dat' index 23 using 1:2 with lines dashtype 3 linecolor rgb '#d55e00' linewidth 2 title 'simulated (1 − δ)-quantile of |X̄_τ*|: 0.398501'
unset multiplot
