# Redraw with: gnuplot fig-sim-compare-sys-v2.gp (in this folder)
set encoding utf8
set terminal svg size 800,500 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-sim-compare-sys-v2.svg'
set title 'fig:sim-compare-sys-v2: plants 1-3 with W ~ N(0, I), and plant 1 uncontrolled' noenhanced
set xlabel 't' noenhanced
set ylabel '|X_t|' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
plot 'fig-sim-compare-sys-v2.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'paper-plant-1 median', \
     'fig-sim-compare-sys-v2.dat' index 1 using 1:2 with lines dashtype 2 linecolor rgb '#0072b2' linewidth 2 title 'paper-plant-1 90th pct', \
     'fig-sim-compare-sys-v2.dat' index 2 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'paper-plant-2 median', \
     'fig-sim-compare-sys-v2.dat' index 3 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 title 'paper-plant-2 90th pct', \
     'fig-sim-compare-sys-v2.dat' index 4 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'paper-plant-3 median', \
     'fig-sim-compare-sys-v2.dat' index 5 using 1:2 with lines dashtype 2 linecolor rgb '#009e73' linewidth 2 title 'paper-plant-3 90th pct', \
     'fig-sim-compare-sys-v2.dat' index 6 using 1:2 with lines dashtype 1 linecolor rgb '#cc79a7' linewidth 2 title 'paper-plant-1 (uncontrolled) median', \
     'fig-sim-compare-sys-v2.dat' index 7 using 1:2 with lines dashtype 2 linecolor rgb '#cc79a7' linewidth 2 title 'paper-plant-1 (uncontrolled) 90th pct'
