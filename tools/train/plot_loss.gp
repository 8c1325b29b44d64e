# Training curves from `tandem-lab train --history FILE` (batch,stage,train_loss,val_loss).
# gnuplot -e "engel='engel_hist.csv'; rollout='rollout_hist.csv'; out='docs/train_loss.png'" tools/train/plot_loss.gp
set datafile separator ','
set terminal pngcairo size 1400,450 font ',10'
set output out
set multiplot layout 1,2
set logscale y
set grid
set xlabel 'batch'
set ylabel 'loss (z units, weighted MSE)'
set title 'engel: one-step then iterated stages (validation batch, 100-batch samples)'
set y2tics
set ytics nomirror
set y2label 'stage k'
plot engel using 1:4 every ::1 with lines lc rgb '#9090ff' title 'val loss', \
     engel using 1:3 every ::1 with lines lc rgb '#c0c0c0' title 'train loss', \
     engel using 1:2 every ::1 axes x1y2 with steps lw 2 lc rgb '#d04000' title 'stage'
unset y2tics
unset y2label
set ytics mirror
set title 'rollout: 50-step loss on own outputs'
plot rollout using 1:4 every ::1 with lines lc rgb '#9090ff' title 'val loss', \
     rollout using 1:3 every ::1 with lines lc rgb '#c0c0c0' title 'train loss'
unset multiplot
